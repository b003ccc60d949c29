#!/usr/bin/env bash
# ctest examples.user_filter: installs the build tree into a scratch prefix, builds this example
# against it with find_package(cmkf) alone, and checks that the suite passes the correct filter
# and fails the same filter with R doubled, on a campaign and on a recording of the model.
set -euo pipefail
build=$1 src=$2 work=$3 model=$4
rm -rf "$work"
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$src" -B "$work/build" -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/build" -j 2 >/dev/null
set +e
"$work/build/verify_my_filter" "$model" "$work/correct" --runs 40 > "$work/correct.log" 2>&1
rc_ok=$?
"$work/build/verify_my_filter" "$model" "$work/r2" --runs 40 --r-scale 2 > "$work/r2.log" 2>&1
rc_bad=$?
set -e
grep -h "verdict" "$work/correct.log" "$work/r2.log" || true
[ "$rc_ok" -eq 0 ] || { echo "correct filter: exit $rc_ok, expected 0 (pass)"; cat "$work/correct.log"; exit 1; }
[ "$rc_bad" -eq 1 ] || { echo "R x2 filter: exit $rc_bad, expected 1 (fail)"; cat "$work/r2.log"; exit 1; }
for d in correct r2; do
  for f in campaign.json evidence.json report.html recording/measurements.csv \
           recording-estimate/estimate.json recording-estimate/evidence.json \
           recording-estimate/report.html; do
    [ -s "$work/$d/$f" ] || { echo "missing $d/$f"; exit 1; }
  done
done
# The recording's verdicts on their own: the correct filter passes, R x2 fails.
grep -q '"verdict": "pass"' "$work/correct/recording-estimate/evidence.json" ||
  { echo "the correct filter does not pass on the recording"; exit 1; }
grep -q '"verdict": "fail"' "$work/r2/recording-estimate/evidence.json" ||
  { echo "R x2 does not fail on the recording"; exit 1; }
echo "user filter: correct passes, R x2 fails (campaign and recording)"
