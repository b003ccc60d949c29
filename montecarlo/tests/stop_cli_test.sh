#!/usr/bin/env bash
# SIGINT and SIGTERM land within a second wherever `cmkf campaign` spends time
# (docs/robustness.md, "Signals"):
#   - inside a run: runs of 1e12 steps (model file) and of 1e7 steps (the seed kernel) stop
#     with exit 130, the campaign's one line naming --resume, and no output in place;
#   - in the validation of a large model (220 states, 1.4 MB: seconds of checks before any
#     file is made): exit 130, one line, nothing made;
#   - a stop inside runs, then --resume: the bytes of an uninterrupted campaign.
# Timing on a loaded 2-core machine: each signal is sent once a condition holds (polled in
# 10 ms steps, at most 10 s), and "within a second" is the time from the signal to the exit,
# allowed 2 s of slack (3 s in all).
set -u
CMKF=$1
# shellcheck source=../../cmake/tests/shell_checks.sh
source "${CMKF_SHELL_CHECKS:?run by ctest (cmkf_shell_checks_env)}"
# A campaign stopped inside its runs: exit 130 within 3 s of the signal, one line naming
# --resume, no output in place and no partial file outside .chunks/.
stopped_in_runs() {  # label SIG out command...
  local label=$1 sig=$2 out=$3
  shift 3
  "$@" --out "$out" > /dev/null 2> "$work/err" &
  local pid=$!
  # The computation has begun once .chunks/config.json is written; then into the first runs.
  wait_for "$pid" "$out/.chunks/config.json"
  sleep 0.5
  kill -"$sig" "$pid" 2>/dev/null
  local took rc
  took=$(wait_end_ms "$pid")
  kill -9 "$pid" 2>/dev/null
  wait "$pid"
  rc=$?
  [ $rc -eq 130 ] || { bad "$label: exit code $rc ($(head -c 300 "$work/err"))"; return; }
  [ "$took" -le 3000 ] && ok || bad "$label: exit $took ms after SIG$sig"
  [ "$(wc -l < "$work/err")" -eq 1 ] && grep -q -- '--resume' "$work/err" && ok \
    || bad "$label: message $(cat "$work/err")"
  [ -z "$(cd "$out" && find . -path ./.chunks -prune -o -type f -print)" ] && ok \
    || bad "$label: left $(cd "$out" && find . -type f | head -3)"
  ls "$out/.chunks"/chunk_*.bin > /dev/null 2>&1 && bad "$label: a stopped run's chunk was written" \
    || ok
}

# --- inside runs ------------------------------------------------------------------------------
cp "$(dirname "${BASH_SOURCE[0]}")/data/track-2state.toml" "$work/track.toml"
# 1.02e12 steps per run (a few recorded steps and blocks, so that the plan is small).
stopped_in_runs "1e12-step runs, SIGTERM" TERM "$work/m12" "$CMKF" campaign \
  --scenario "$work/track.toml" --runs 4 --seed 1 --set duration=5.1e11 \
  --set campaign.record_every=510000000 --set campaign.raw_runs=0 --set campaign.block=2.55e11 \
  --set 'campaign.checkpoints=[]' --threads 2 --quiet
# The seed kernel's library estimator ("gls"): seconds per run of 5e6 steps.
stopped_in_runs "seed kernel, 5e6-step runs, SIGINT" INT "$work/s7" "$CMKF" campaign \
  --runs 4 --seed 1 --set duration=5e5 --set 'filter.estimator="gls"' \
  --set campaign.record_every=100000 --set campaign.raw_runs=0 --set campaign.block=1e5 \
  --threads 2 --quiet

# --- in the validation of a large model ----------------------------------------------------
awk -v n=220 'function row(i, v,  j, s) { s = "["; for (j = 0; j < n; ++j) s = s (j ? ", " : "") (i == j ? v : "0.0"); return s "]" }
function mat(v,  i, s) { s = "["; for (i = 0; i < n; ++i) s = s (i ? ", " : "") row(i, v); return s "]" }
function names(p,  i, s) { s = "["; for (i = 0; i < n; ++i) s = s (i ? ", " : "") "\"" p i "\""; return s "]" }
BEGIN {
  print "dt = 1.0\nduration = 4.0\n[model]"
  print "states = " names("s"); print "inputs = []"; print "measurements = " names("m")
  print "parameters = [\"q\"]"
  print "F = " mat("0.999"); print "H = " mat("1.0"); print "Q0 = " mat("0.0")
  print "Phi = [" mat("0.01") "]"; print "R = " mat("1.0")
  s = "["; for (i = 0; i < n; ++i) s = s (i ? ", " : "") "0.0"; print "x0 = " s "]"
  print "P0 = " mat("1.0")
  print "measure_every = 1\n[model.input]\nkind = \"zero\"\n[truth]\ntheta = [0.01]"
  print "[filter]\ntheta0 = [0.02]\nestimator = \"cm\"\n[campaign]\nrecord_every = 1"
  print "block = 2.0\nraw_runs = 0"
}' > "$work/large.toml"
landed=0
for sig in INT TERM; do
  out="$work/large$sig"
  "$CMKF" campaign --scenario "$work/large.toml" --runs 2 --seed 1 --no-verify --quiet \
    --out "$out" > /dev/null 2> "$work/err" &
  pid=$!
  sleep 1
  if kill -0 "$pid" 2>/dev/null && [ ! -e "$out" ]; then  # still validating
    kill -$sig "$pid"
    took=$(wait_end_ms "$pid")
    kill -9 "$pid" 2>/dev/null
    wait "$pid"
    rc=$?
    landed=$((landed + 1))
    [ $rc -eq 130 ] && ok || bad "validation SIG$sig: exit code $rc ($(head -c 300 "$work/err"))"
    [ "$took" -le 3000 ] && ok || bad "validation SIG$sig: exit $took ms after the signal"
    [ "$(wc -l < "$work/err")" -eq 1 ] && grep -q '^cmkf: \(interrupted\|terminated\)' "$work/err" \
      && ok || bad "validation SIG$sig message: $(cat "$work/err")"
    [ ! -e "$out" ] && ok || bad "validation SIG$sig left $out"
  else
    wait "$pid"
  fi
done
[ $landed -gt 0 ] && ok || bad "the large model's validation ended within 1 s: the test tested nothing"
echo "signals landed in $landed of 2 validations"

# --- a stop inside runs, then --resume: the bytes of one uninterrupted campaign ------------
args=(--runs 16 --seed 2 --set duration=30000.0 --set campaign.chunk_runs=2 --set campaign.raw_runs=2
      --set campaign.block=3000.0 --set campaign.record_every=100 --threads 2 --quiet --no-verify)
"$CMKF" campaign "${args[@]}" --out "$work/ref" || bad "reference campaign"
out="$work/resumed"
"$CMKF" campaign "${args[@]}" --out "$out" 2> "$work/err" &
pid=$!
wait_for "$pid" "$out/.chunks/chunk_000000.bin"
kill -INT "$pid" 2>/dev/null
wait "$pid"
rc=$?
[ $rc -eq 130 ] || [ $rc -eq 0 ] || bad "SIGINT inside runs: exit code $rc ($(cat "$work/err"))"
[ $rc -eq 0 ] || "$CMKF" campaign "${args[@]}" --resume --out "$out" || bad "--resume"
for f in campaign.json ensemble.csv runs.csv blocks.csv raw/run_0000.csv raw/run_0001.csv; do
  cmp -s "$work/ref/$f" "$out/$f" && ok || bad "stopped (exit $rc) and resumed: $f differs"
done

checks_summary
