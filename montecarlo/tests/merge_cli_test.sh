#!/usr/bin/env bash
# `cmkf merge` into a folder, as `cmkf campaign` writes one (docs/robustness.md, "Signals" and
# "Concurrency"):
#   - kill -9 during a merge, then the same merge: refused without --resume (one line naming
#     --resume), completed with it, to the bytes of one whole campaign; --resume again finds it
#     complete;
#   - two merges into one folder at once: the second fails at once with one line naming the
#     lock (.chunks/lock), and the first one's outputs are complete and intact;
#   - SIGINT or SIGTERM during a merge: exit 130 within a second of the signal, and no folder
#     left behind (the merge created it).
# Timing on a loaded 2-core machine: conditions are polled (10 ms steps, up to 10 s) instead
# of fixed sleeps, and "within a second" is checked with 2 s of slack (3 s in all).
set -u
CMKF=$1
# shellcheck source=../../cmake/tests/shell_checks.sh
source "${CMKF_SHELL_CHECKS:?run by ctest (cmkf_shell_checks_env)}"

# Shards whose merge takes about a second here (40 raw files of 6000 rows): long enough for a
# signal, a kill or a second merge to land in it.
args=(--runs 40 --seed 3 --set duration=600.0 --set campaign.raw_runs=40 --set campaign.raw_every=1
      --set campaign.chunk_runs=4 --threads 2 --quiet)
for k in 0 1; do
  "$CMKF" campaign "${args[@]}" --shard "$k/2" --out "$work/s$k" || bad "shard $k/2"
done
"$CMKF" campaign "${args[@]}" --no-verify --out "$work/ref" || bad "reference campaign"
same_outputs() {  # dir label
  local f
  for f in campaign.json ensemble.csv runs.csv blocks.csv raw/run_0000.csv raw/run_0039.csv; do
    cmp -s "$work/ref/$f" "$1/$f" || { bad "$2: $f differs from one whole campaign"; return; }
  done
  [ -z "$(find "$1" -name '*.partial' -o -name '.chunks' -o -name '*.tmp-*')" ] && ok \
    || bad "$2: left $(find "$1" -name '*.partial' -o -name '.chunks' | head -3)"
}

# --- kill -9, then the same merge ------------------------------------------------------------
killed=0
for trial in 1 2 3; do
  out="$work/k$trial"
  "$CMKF" merge "$work/s0" "$work/s1" --out "$out" --quiet &
  pid=$!
  # Into the fold: trial 1 as soon as the lock is taken, the others once raw files are written.
  target="$out/.chunks/lock"; [ "$trial" -gt 1 ] && target="$out/raw"
  wait_for "$pid" "$target"
  [ "$trial" -eq 3 ] && sleep 0.3
  kill -9 "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  rc=$?
  if [ $rc -eq 137 ] && [ ! -e "$out/campaign.json" ]; then
    killed=$((killed + 1))
    "$CMKF" merge "$work/s0" "$work/s1" --out "$out" --quiet 2> "$work/err"; rc=$?
    [ $rc -eq 2 ] && [ "$(wc -l < "$work/err")" -eq 1 ] && grep -q -- 'pass --resume' "$work/err" \
      && ok || bad "merge again after kill -9 (trial $trial): rc $rc $(cat "$work/err")"
    "$CMKF" merge "$work/s0" "$work/s1" --out "$out" --resume --quiet 2> "$work/err" \
      && ok || bad "merge --resume after kill -9 (trial $trial): $(cat "$work/err")"
  fi
  same_outputs "$out" "kill -9 (trial $trial, rc $rc), then merge --resume"
done
[ $killed -gt 0 ] && ok || bad "no kill -9 landed during a merge: the test tested nothing"
echo "kill -9 interrupted $killed of 3 merges"
"$CMKF" merge "$work/s0" "$work/s1" --out "$work/k1" --resume > "$work/stdout" 2>&1 \
  && grep -q 'already complete' "$work/stdout" && ok \
  || bad "merge --resume of a complete merge: $(cat "$work/stdout")"

# --- two merges into one folder at once ------------------------------------------------------
raced=0
for trial in 1 2 3; do
  out="$work/c$trial"
  "$CMKF" merge "$work/s0" "$work/s1" --out "$out" --quiet 2> "$work/first.err" &
  pid=$!
  wait_for "$pid" "$out/.runs.csv.partial"  # into its fold
  t0=$(now_ms)
  "$CMKF" merge "$work/s0" "$work/s1" --out "$out" --quiet 2> "$work/second.err"; rc=$?
  took=$(( $(now_ms) - t0 ))
  first_running=0; kill -0 "$pid" 2>/dev/null && first_running=1
  wait "$pid"; first_rc=$?
  [ $first_rc -eq 0 ] && ok || bad "first of two merges: rc $first_rc $(cat "$work/first.err")"
  if [ $first_running -eq 1 ]; then
    raced=$((raced + 1))
    [ $rc -eq 2 ] && [ "$(wc -l < "$work/second.err")" -eq 1 ] \
      && grep -q "^cmkf: error: .*c$trial:0: .*\.chunks/lock" "$work/second.err" && ok \
      || bad "second of two merges: rc $rc $(cat "$work/second.err")"
    [ $took -le 3000 ] && ok || bad "the second merge took $took ms to fail (not at once)"
  else
    [ $rc -eq 2 ] && ok || bad "merge into a complete merge's folder: rc $rc"
  fi
  same_outputs "$out" "two merges at once (trial $trial)"
done
[ $raced -gt 0 ] && ok || bad "no second merge ran beside the first: the test tested nothing"
echo "$raced of 3 second merges ran beside the first"

# --- SIGINT and SIGTERM during a merge ---------------------------------------------------------
stopped=0
for trial in 1 2 3 4; do
  sig=INT; [ $((trial % 2)) -eq 0 ] && sig=TERM
  out="$work/i$trial"
  "$CMKF" merge "$work/s0" "$work/s1" --out "$out" --quiet 2> "$work/err" &
  pid=$!
  # The folders the fold makes (DIR, DIR/raw/) exist: the case that left DIR behind.
  wait_for "$pid" "$out/raw"
  [ "$trial" -gt 2 ] && sleep 0.2
  kill -$sig "$pid" 2>/dev/null
  took=$(wait_end_ms "$pid")
  wait "$pid"
  rc=$?
  if [ $rc -eq 130 ]; then
    stopped=$((stopped + 1))
    [ "$took" -le 3000 ] && ok || bad "merge SIG$sig: exit $took ms after the signal"
    [ "$(wc -l < "$work/err")" -eq 1 ] && grep -q '^cmkf: \(interrupted\|terminated\)' "$work/err" \
      && ok || bad "merge SIG$sig message: $(cat "$work/err")"
    [ ! -e "$out" ] && ok || bad "merge SIG$sig left $out: $(ls -A "$out" | tr '\n' ' ')"
  else
    [ $rc -eq 0 ] && ok || bad "merge SIG$sig: exit code $rc $(cat "$work/err")"
    same_outputs "$out" "merge SIG$sig after its commit"
  fi
done
[ $stopped -gt 0 ] && ok || bad "no signal landed during a merge: the test tested nothing"
echo "signals stopped $stopped of 4 merges"

checks_summary
