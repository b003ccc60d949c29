#!/usr/bin/env bash
# `mpirun -np 2 cmkf campaign ...` gives the same bytes as one process (threads inside ranks
# too), and the MPI build still runs without a launcher.
set -u
CMKF=$1
MPIRUN=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fails=0
bad() { echo "FAIL: $*"; fails=$((fails + 1)); }
# The bytes are the subject, not the verdict (the seed estimator fails checks on 90 s of data).
args=(--runs 30 --seed 11 --set duration=90.0 --set campaign.raw_runs=3 --set campaign.chunk_runs=2
      --no-verify --no-report)
"$CMKF" campaign "${args[@]}" --quiet --out "$work/one" || bad "single process"
"$MPIRUN" --allow-run-as-root --oversubscribe -np 2 "$CMKF" campaign "${args[@]}" --out "$work/mpi2" \
  > "$work/mpi2.out" 2>&1 || bad "mpirun -np 2: $(cat "$work/mpi2.out")"
"$MPIRUN" --allow-run-as-root --oversubscribe -np 3 "$CMKF" campaign "${args[@]}" --threads 2 --quiet \
  --out "$work/mpi3" > "$work/mpi3.out" 2>&1 || bad "mpirun -np 3 --threads 2: $(cat "$work/mpi3.out")"
for d in mpi2 mpi3; do
  for f in campaign.json ensemble.csv runs.csv blocks.csv raw/run_0000.csv raw/run_0002.csv; do
    cmp -s "$work/one/$f" "$work/$d/$f" || bad "$d: $f differs from the single process"
  done
done
grep -q '"processes": 2' "$work/mpi2/run.json" || bad "run.json does not record 2 processes"
grep -c 'campaign:' "$work/mpi2.out" | grep -qx 1 || bad "summary not printed exactly once: $(cat "$work/mpi2.out")"
# Bad input under mpirun: exit code 2 and one message (from rank 0).
"$MPIRUN" --allow-run-as-root --oversubscribe -np 2 "$CMKF" campaign --runs 0 --out "$work/bad" \
  > "$work/bad.out" 2>&1
rc=$?
[ $rc -ne 0 ] || bad "mpirun with --runs 0 succeeded"
[ "$(grep -c 'cmkf: error: <command line>:0: --runs: 0 is not in \[2, ' "$work/bad.out")" -eq 1 ] \
  || bad "error not reported once: $(cat "$work/bad.out")"
[ "$fails" -eq 0 ] && echo "MPI campaign OK"
[ "$fails" -eq 0 ]
