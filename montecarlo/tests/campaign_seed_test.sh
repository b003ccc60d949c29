#!/usr/bin/env bash
# The seed scenario's 1-hour, 100-run campaign (the issue's CI campaign), with 2 threads into a
# temporary directory; checks every output file's row count and prints the throughput line.
set -u
CMKF=$1
# shellcheck source=../../cmake/tests/shell_checks.sh
source "${CMKF_SHELL_CHECKS:?run by ctest (cmkf_shell_checks_env)}"
start=$(date +%s%N)
# The campaign ends with its verdict: 0 pass, 1 fail (the seed estimator is expected to fail
# its consistency requirements during the first hour); 2 or more is an error.
"$CMKF" campaign --scenario seed --threads 2 --out "$work/c"
rc=$?
[ $rc -le 1 ] || bad "campaign failed with exit code $rc"
end=$(date +%s%N)
echo "wall time: $(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", (b - a) / 1e9 }') s"
c=$work/c
rows() { wc -l < "$1"; }
[ "$(rows "$c/ensemble.csv")" -eq 3602 ] || bad "ensemble.csv: $(rows "$c/ensemble.csv") lines, expected 3602"
[ "$(rows "$c/runs.csv")" -eq 101 ] || bad "runs.csv: $(rows "$c/runs.csv") lines, expected 101"
[ "$(rows "$c/blocks.csv")" -eq 6001 ] || bad "blocks.csv: $(rows "$c/blocks.csv") lines, expected 6001"
# The default raw files: runs 0-4, every 10th step (1 s).
n=$(ls "$c/raw" | wc -l)
[ "$n" -eq 5 ] || bad "raw/: $n files, expected 5"
for f in "$c"/raw/run_000{0,4}.csv; do
  [ "$(rows "$f")" -eq 3602 ] || bad "$f: $(rows "$f") lines, expected 3602"
done
# The default outputs stay small (docs/cli.md, "Monte Carlo campaigns": 27 MB at 1000 runs).
kb=$(du -sk "$c" | cut -f1)
[ "$kb" -le 20000 ] || bad "outputs of 100 runs take $kb kB, more than 20 MB"
grep -q '"runs_in_outputs": 100' "$c/campaign.json" || bad "campaign.json runs_in_outputs"
[ -f "$c/evidence.json" ] && [ -f "$c/report.html" ] || bad "evidence.json or report.html missing"
du -sh "$c" | sed 's/^/output size: /'
[ "$fails" -eq 0 ] && echo "seed campaign OK"
[ "$fails" -eq 0 ]
