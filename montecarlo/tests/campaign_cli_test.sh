#!/usr/bin/env bash
# End-to-end checks of `cmkf campaign` and `cmkf merge`:
#   - byte-identical ensemble/runs/blocks/raw files for --threads 1 and 2, and for shards merged;
#   - `cmkf simulate --seed S --run r` reproduces campaign run r's truth (raw file, as text);
#   - kill -9 at random moments, then --resume, gives the bytes of an uninterrupted campaign;
#   - SIGINT stops with exit code 130 and a message naming --resume; during report or verify
#     it leaves the campaign folder as it was;
#   - every bad input exits 2 with one stderr line `cmkf: error: FILE:LINE: ...` and leaves no
#     output that looks complete.
set -u
CMKF=$1
# shellcheck source=../../cmake/tests/shell_checks.sh
source "${CMKF_SHELL_CHECKS:?run by ctest (cmkf_shell_checks_env)}"
RANDOM=20240613  # the kill delays are random but reproducible from run to run

small=(--runs 24 --seed 5 --set duration=60.0 --set campaign.raw_runs=2 --set campaign.raw_every=1
       --set campaign.block=20.0)
same_outputs() {  # dirA dirB label
  local f
  for f in campaign.json ensemble.csv runs.csv blocks.csv raw/run_0000.csv raw/run_0001.csv; do
    cmp -s "$1/$f" "$2/$f" || { bad "$3: $f differs"; return; }
  done
  ok
}

# --- happy path, threads, shards ---------------------------------------------------------
# These campaigns are about their outputs: a verdict (exit 0 or 1) ends a complete campaign (the
# built-in windows are fractions of the record, and the seed's estimator fails some of its
# checks on a minute of data).
"$CMKF" campaign "${small[@]}" --threads 1 --quiet --out "$work/t1" > "$work/t1.out"
[ $? -le 1 ] || bad "campaign 1 thread"
"$CMKF" campaign "${small[@]}" --threads 2 --out "$work/t2" > "$work/summary"
[ $? -le 1 ] || bad "campaign 2 threads"
same_outputs "$work/t1" "$work/t2" "threads 1 vs 2"
# The old name of covariance matching, "seed" (docs/cli.md, "Estimator names"): the CSV bytes
# of "cm" (the default), "cm" recorded, one note; in a list it runs into OUT/cm.
"$CMKF" campaign "${small[@]}" --threads 2 --no-report --set 'filter.estimator="seed"' \
  --out "$work/old" > /dev/null 2> "$work/old.err"
rc=$?
[ $rc -le 1 ] && ok || bad "campaign \"seed\": exit code $rc"
note='cmkf: note: filter.estimator "seed" is the old name of "cm" (covariance matching); it runs as "cm"'
[ "$(grep -c '^cmkf: note:' "$work/old.err")" -eq 1 ] && grep -qxF "$note" "$work/old.err" && ok \
  || bad "campaign \"seed\": not one note: $(cat "$work/old.err")"
differs=""
for f in ensemble.csv runs.csv blocks.csv raw/run_0000.csv raw/run_0001.csv; do
  cmp -s "$work/t1/$f" "$work/old/$f" || differs="$differs $f"
done
[ -z "$differs" ] && ok || bad "\"seed\" vs \"cm\": differ:$differs"
python3 - "$work/old/campaign.json" "$work/old/evidence.json" <<'PY' && ok || bad "campaign \"seed\" not recorded as \"cm\""
import json, sys
c, e = (json.load(open(p)) for p in sys.argv[1:])
assert c["model"]["estimator"] == "cm" and c["config"]["filter"]["estimator"] == "cm", c["model"]
assert e["estimator"] == "cm", e["estimator"]
PY
"$CMKF" campaign "${small[@]}" --no-verify --set 'filter.estimator=["seed","fixed"]' \
  --out "$work/oldpair" > /dev/null 2> "$work/oldpair.err" || bad "paired campaign with \"seed\""
[ "$(grep -c '^cmkf: note:' "$work/oldpair.err")" -eq 1 ] && ok \
  || bad "paired \"seed\": not one note: $(cat "$work/oldpair.err")"
cmp -s "$work/t1/ensemble.csv" "$work/oldpair/cm/ensemble.csv" && ok \
  || bad "paired \"seed\": OUT/cm is not the campaign of \"cm\""
rm -rf "$work/old" "$work/oldpair"
# A campaign.json of format 4, which named covariance matching "seed", is still verified and
# reported, its estimator read as "cm" (run.json tied to the edited bytes, as format 4 wrote it).
cp -r "$work/t1" "$work/v4"
rm -rf "$work/v4/evidence.json" "$work/v4/report.html" "$work/v4/report.md" "$work/v4/figures" \
  "$work/v4/manifest.sha256"
sed -i 's/"cmkf-campaign-5"/"cmkf-campaign-4"/; s/"estimator": "cm"/"estimator": "seed"/' \
  "$work/v4/campaign.json"
python3 - "$work/v4" <<'PY'
import hashlib, json, sys
d = sys.argv[1]
run = json.load(open(d + "/run.json"))
run["campaign_json_sha256"] = hashlib.sha256(open(d + "/campaign.json", "rb").read()).hexdigest()
json.dump(run, open(d + "/run.json", "w"), indent=2)
PY
[ "$(grep -c '"estimator": "seed"' "$work/v4/campaign.json")" -eq 2 ] && ok || bad "format 4 copy"
"$CMKF" verify "$work/v4" --quiet
rc=$?
[ $rc -le 1 ] && grep -q '"estimator": "cm"' "$work/v4/evidence.json" && ok \
  || bad "verify of a format-4 campaign: exit $rc"
python3 - "$work/t1/evidence.json" "$work/v4/evidence.json" <<'PY' && ok || bad "format 4: another verdict"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
a.pop("judged"); b.pop("judged")  # campaign.json's record: other bytes
assert a == b
PY
"$CMKF" report "$work/v4" --quiet && ok || bad "report of a format-4 campaign"
rm -rf "$work/v4"
grep -q 'run-steps/s' "$work/summary" && ok || bad "no throughput summary: $(cat "$work/summary")"
[ ! -s "$work/t1.out" ] && ok || bad "--quiet printed something"
[ "$(wc -l < "$work/t1/runs.csv")" -eq 25 ] && ok || bad "runs.csv rows"
[ "$(wc -l < "$work/t1/ensemble.csv")" -eq 62 ] && ok || bad "ensemble.csv rows"
[ "$(wc -l < "$work/t1/blocks.csv")" -eq 73 ] && ok || bad "blocks.csv rows"
[ "$(wc -l < "$work/t1/raw/run_0001.csv")" -eq 602 ] && ok || bad "raw rows"
[ ! -e "$work/t1/raw/run_0002.csv" ] && ok || bad "raw file beyond raw_runs"
[ ! -e "$work/t1/.chunks" ] && ok || bad "checkpoints left in a whole campaign"
grep -q '"format": "cmkf-campaign-5"' "$work/t1/campaign.json" && ok || bad "campaign.json format"
grep -q '"format": "cmkf-run-1"' "$work/t1/run.json" && ok || bad "run.json format"
grep -q '"threads": 2' "$work/t2/run.json" && ok || bad "run.json throughput threads"
# Without --threads: the CPUs this process may use (nproc), one per core of a 2-core job;
# shared among the ranks of a node under MPI. The outputs are the same bytes.
"$CMKF" campaign "${small[@]}" --quiet --out "$work/tdef"
[ $? -le 1 ] || bad "campaign default threads"
same_outputs "$work/t1" "$work/tdef" "threads 1 vs default"
grep -q "\"threads\": $(nproc)\$" "$work/tdef/run.json" && ok || bad "default threads != nproc"
rm -rf "$work/tdef"
OMPI_COMM_WORLD_LOCAL_SIZE=$(($(nproc) * 2)) "$CMKF" campaign "${small[@]}" --quiet --out "$work/tdef" \
  2>/dev/null; rc=$?
# (a cmkf built without MPI refuses a job that looks started by mpirun only by
# OMPI_COMM_WORLD_SIZE; the local size alone just divides the CPUs)
[ $rc -le 1 ] && grep -q '"threads": 1$' "$work/tdef/run.json" && ok \
  || bad "default threads with more local ranks than CPUs: exit $rc"
# Integrity records: sha256sum agrees with campaign.json; an altered data file is refused by
# verify, report and --resume (exit 2, located), and verify writes no evidence from it.
rec=$(grep -A1 '"name": "runs.csv"' "$work/t1/campaign.json" | grep -o '[0-9a-f]\{64\}')
[ "$rec" = "$(sha256sum "$work/t1/runs.csv" | cut -c1-64)" ] && ok || bad "runs.csv record vs sha256sum"
cp -r "$work/t1" "$work/alt"
rm -f "$work/alt/evidence.json"
awk 'NR == 3 { for (i = 1; i <= length($0); i++) { c = substr($0, i, 1)
  if (c ~ /[1-8]/) { $0 = substr($0, 1, i - 1) (c + 1) substr($0, i + 1); break } } } { print }' \
  "$work/t1/ensemble.csv" > "$work/alt/ensemble.csv"  # one digit changed, same size
for cmd in verify report; do
  "$CMKF" "$cmd" "$work/alt" > /dev/null 2> "$work/alt.err"; rc=$?
  [ "$rc" -eq 2 ] && grep -q "^cmkf: error: .*alt/ensemble.csv:0: .*does not match campaign.json" "$work/alt.err" \
    && ok || bad "$cmd on an altered ensemble.csv: rc $rc $(cat "$work/alt.err")"
done
[ ! -e "$work/alt/evidence.json" ] && ok || bad "verify wrote evidence from altered data"
"$CMKF" campaign "${small[@]}" --resume --quiet --out "$work/alt" 2> "$work/alt.err"; rc=$?
[ "$rc" -eq 2 ] && ok || bad "--resume called an altered campaign complete: rc $rc"
for k in 0 1 2; do
  "$CMKF" campaign "${small[@]}" --shard "$k/3" --quiet --out "$work/s$k" || bad "shard $k/3"
done
"$CMKF" merge "$work/s1" "$work/s0" "$work/s2" --out "$work/merged" --quiet || bad "merge"
same_outputs "$work/t1" "$work/merged" "shards merged vs one campaign"

# --- a model file: the generic kernel, same exactness, the model's names in the columns ------
cp "$(dirname "${BASH_SOURCE[0]}")/data/track-2state.toml" "$work/track.toml"
cat >> "$work/track.toml" <<'TOML'
[campaign]
record_every = 6
block = 9.0
raw_runs = 2
checkpoints = [15.0, 30.0]
TOML
model=(--scenario "$work/track.toml" --runs 12 --seed 4 --no-verify --quiet)
"$CMKF" campaign "${model[@]}" --threads 1 --out "$work/m1" || bad "model campaign 1 thread"
"$CMKF" campaign "${model[@]}" --threads 2 --out "$work/m2" || bad "model campaign 2 threads"
same_outputs "$work/m1" "$work/m2" "model file: threads 1 vs 2"
for k in 0 1; do
  "$CMKF" campaign "${model[@]}" --set campaign.chunk_runs=4 --shard "$k/2" --out "$work/ms$k" \
    || bad "model shard $k/2"
done
"$CMKF" campaign "${model[@]}" --set campaign.chunk_runs=4 --out "$work/m4" || bad "model 4-run chunks"
"$CMKF" merge "$work/ms1" "$work/ms0" --out "$work/mmerged" --quiet || bad "model merge"
same_outputs "$work/m4" "$work/mmerged" "model file: shards merged vs one campaign"
head -1 "$work/m1/ensemble.csv" | grep -q '^step,t,runs,nees_mean,nis_mean,err_mean_p,err_rms_p,sd_mean_p,nees_comp_mean_p,err_mean_v,' \
  && ok || bad "model ensemble.csv header: $(head -1 "$work/m1/ensemble.csv")"
head -1 "$work/m1/runs.csv" | grep -q ',theta_q@15,theta_raw_q@15,theta_q@30,theta_raw_q@30,rho_p_1,' \
  && ok || bad "model runs.csv header: $(head -1 "$work/m1/runs.csv")"
grep -q '"kind": "model"' "$work/m1/campaign.json" && ok || bad "campaign.json model kind"
[ "$(wc -l < "$work/m1/ensemble.csv")" -eq 12 ] && ok || bad "model ensemble.csv rows"
# Raw rows at steps without a measurement have an empty nis cell (the last column).
[ "$(sed -n 3p "$work/m1/raw/run_0000.csv" | awk -F, '{print $NF}')" = "" ] && ok || bad "nis at a prediction-only step"

# --- a list of estimators: one campaign per estimator on the same data (paired) -------------
"$CMKF" campaign "${small[@]}" --set 'filter.estimator=["fixed","ml"]' --quiet --out "$work/pair"
rc=$?
[ $rc -le 1 ] && ok || bad "paired campaign exit code $rc"
for e in fixed ml; do
  [ -s "$work/pair/$e/evidence.json" ] && grep -q "\"estimator\": \"$e\"" "$work/pair/$e/evidence.json" \
    && ok || bad "paired campaign: no evidence for $e"
done
if cmp -s <(cut -d, -f1-7 "$work/pair/fixed/raw/run_0001.csv") <(cut -d, -f1-7 "$work/pair/ml/raw/run_0001.csv"); then
  ok
else
  bad "paired campaigns do not share the truth"
fi
cmp -s <(cut -d, -f8- "$work/pair/fixed/raw/run_0001.csv") <(cut -d, -f8- "$work/pair/ml/raw/run_0001.csv") \
  && bad "fixed and ml filters gave the same estimates" || ok

# The baselines in one paired campaign, on the seed scenario and on a model file: each verified.
"$CMKF" campaign "${small[@]}" --set 'filter.estimator=["gls","als","sage_husa","vb"]' --quiet \
  --out "$work/base"
rc=$?
[ $rc -le 1 ] && ok || bad "baseline paired campaign exit code $rc"
# (20 measurements: ALS solves from 3 on, not after its default 100.)
"$CMKF" campaign --scenario "$work/track.toml" --runs 12 --seed 4 --quiet \
  --set 'filter.estimator=["gls","als","sage_husa","vb"]' --set filter.als.lags=2 \
  --set filter.als.solve_every=1 --out "$work/mbase"
rc=$?
[ $rc -le 1 ] && ok || bad "baseline paired campaign on a model file: exit code $rc"
for e in gls als sage_husa vb; do
  for d in base mbase; do
    [ -s "$work/$d/$e/evidence.json" ] && grep -q "\"estimator\": \"$e\"" "$work/$d/$e/evidence.json" \
      && ok || bad "paired baseline campaign $d: no evidence for $e"
  done
done
[ -s "$work/base/comparison.json" ] && [ -s "$work/mbase/comparison.json" ] && ok \
  || bad "baseline paired campaign: no comparison.json"

# Runs that diverge fail the verdict (docs/math.md, "Divergent runs"): Sage-Husa on the seed
# scenario, 24 runs of 1 h, seed 5 loses runs 16 and 21 (their NEES and NIS go undefined). The
# campaign is verified (exit 1, not 2), each rejection names the runs, and the comparison
# counts them with the runs whose estimate ended beyond a factor 10 (all 24 here).
"$CMKF" campaign --scenario seed --runs 24 --seed 5 --set campaign.raw_runs=0 \
  --set 'filter.estimator=["sage_husa","ml"]' --quiet --out "$work/diverge"
rc=$?
[ $rc -eq 1 ] && ok || bad "campaign with diverged runs: exit code $rc, expected 1"
grep -q '"verdict": "fail"' "$work/diverge/sage_husa/evidence.json" \
  && grep -q '2 of 24 runs diverged (runs 16, 21)' "$work/diverge/sage_husa/evidence.json" \
  && ok || bad "diverged runs: no failing check naming them"
grep -q '"verdict": "pass"' "$work/diverge/ml/evidence.json" && ok || bad "diverged runs: ml"
grep -q '"divergent_runs": 24' "$work/diverge/comparison.json" \
  && ok || bad "diverged runs: not counted in the comparison"

# --- the campaign's truth is `cmkf simulate`'s ---------------------------------------------
"$CMKF" simulate --seed 5 --run 1 --duration 60 --out "$work/sim" || bad "simulate"
if cmp -s <(tail -n +2 "$work/sim/truth.csv") <(cut -d, -f1-7 "$work/t1/raw/run_0001.csv" | tail -n +2); then
  ok
else
  bad "simulate --run 1 truth differs from campaign run 1"
fi

# --- kill -9 and SIGINT, then --resume ----------------------------------------------------
long=(--runs 960 --seed 3 --set duration=300.0 --set campaign.raw_runs=2 --set campaign.chunk_runs=2
      --set campaign.block=50.0 --threads 2)
"$CMKF" campaign "${long[@]}" --quiet --out "$work/ref"
[ $? -le 1 ] || bad "reference campaign"
killed=0
for trial in 1 2 3 4; do
  out="$work/kill$trial"
  delay=$(printf '0.%02d' $((2 + RANDOM % 18)))
  "$CMKF" campaign "${long[@]}" --quiet --out "$out" &
  pid=$!
  sleep "$delay"
  kill -9 "$pid" 2>/dev/null
  wait "$pid" 2>/dev/null
  rc=$?
  if [ $rc -ne 0 ]; then
    killed=$((killed + 1))
    [ ! -e "$out/campaign.json" ] && ok || bad "kill $trial: campaign.json after kill -9"
    "$CMKF" campaign "${long[@]}" --quiet --resume --out "$out"
    [ $? -le 1 ] || bad "resume after kill $trial"
  fi
  same_outputs "$work/ref" "$out" "kill -9 after ${delay}s (rc $rc) then --resume"
done
[ $killed -gt 0 ] && ok || bad "no kill -9 landed before the campaign ended: the test tested nothing"
echo "kill -9 interrupted $killed of 4 campaigns"
# SIGINT (Ctrl-C) and SIGTERM (kill, a batch system's limit) stop the same clean way.
for sig in INT TERM; do
  out="$work/int$sig"
  "$CMKF" campaign "${long[@]}" --out "$out" > /dev/null 2> "$work/int.err" &
  pid=$!
  sleep 0.15
  kill -$sig "$pid"
  wait "$pid"
  rc=$?
  if [ $rc -eq 130 ]; then
    grep -q -- '--resume' "$work/int.err" && ok || bad "SIG$sig message: $(cat "$work/int.err")"
    [ "$(wc -l < "$work/int.err")" -eq 1 ] && ok || bad "SIG$sig message not one line: $(cat "$work/int.err")"
    [ ! -e "$out/ensemble.csv" ] && ok || bad "outputs after SIG$sig"
    ls "$out/.chunks"/chunk_*.bin > /dev/null 2>&1 && ok || bad "no checkpoints after SIG$sig"
    "$CMKF" campaign "${long[@]}" --quiet --resume --out "$out"
    [ $? -le 1 ] || bad "resume after SIG$sig"
  else
    [ $rc -eq 0 ] && ok || bad "SIG$sig: exit code $rc, expected 130"
  fi
  same_outputs "$work/ref" "$out" "SIG$sig then --resume"
done
"$CMKF" campaign "${long[@]}" --resume --out "$out" | grep -q 'already complete' && ok \
  || bad "resume of a complete campaign"

# SIGINT and SIGTERM during `cmkf report` and `cmkf verify` (which have no checkpoints): one
# line, exit 130, and the campaign folder exactly as it was (no partial file, no figures/ left);
# or, if the command finished first, exit 0/1 with its outputs complete.
# Every step of 20 raw runs (not the default tenth): report and verify then take long enough
# (about 1.5 s and 0.3 s) for the signals below to land while they work.
"$CMKF" campaign "${long[@]}" --no-verify --no-report --quiet --set campaign.raw_runs=20 \
  --set campaign.raw_every=1 --out "$work/rep" || bad "campaign for the report signals"
folder_state() { (cd "$1" && find . -printf '%y %p\n' | LC_ALL=C sort && find . -type f -print0 \
  | LC_ALL=C sort -z | xargs -0 -r sha256sum); }
stopped=0
# A signal can only be taken once main runs: before it (the loader, a sanitizer's runtime: tens
# of ms) the kernel's default action applies to any program. The delays start after the
# measured start-up time of this build.
t_a=$(date +%s%N); "$CMKF" --version > /dev/null; t_b=$(date +%s%N)
startup_ms=$(( (t_b - t_a) / 1000000 ))
for trial in 1 2 3 4 5 6; do
  sig=INT; [ $((trial % 2)) -eq 0 ] && sig=TERM
  cmd=report; out_file=report.html; [ $trial -gt 4 ] && { cmd=verify; out_file=evidence.json; }
  rm -rf "$work/rep/figures" "$work/rep/report.html" "$work/rep/report.md" \
    "$work/rep/manifest.sha256" "$work/rep/evidence.json"
  [ $cmd = report ] && { "$CMKF" verify "$work/rep" --quiet; [ $? -le 1 ] || bad "verify for report"; }
  before=$(folder_state "$work/rep")
  delay_ms=$((startup_ms + 10 + RANDOM % 290))
  delay=$(printf '%d.%03d' $((delay_ms / 1000)) $((delay_ms % 1000)))
  "$CMKF" $cmd "$work/rep" --quiet > /dev/null 2> "$work/sig.err" &
  pid=$!
  sleep "$delay"
  kill -$sig "$pid" 2>/dev/null
  wait "$pid"
  rc=$?
  if [ $rc -eq 130 ]; then
    stopped=$((stopped + 1))
    [ "$(wc -l < "$work/sig.err")" -eq 1 ] && grep -q '^cmkf: \(interrupted\|terminated\)' "$work/sig.err" \
      && ok || bad "$cmd SIG$sig message: $(cat "$work/sig.err")"
    [ "$(folder_state "$work/rep")" = "$before" ] && ok \
      || bad "$cmd SIG$sig after ${delay}s left the folder changed: $(cd "$work/rep" && ls -A)"
  else
    [ $rc -le 1 ] && [ -s "$work/rep/$out_file" ] && ok || bad "$cmd SIG$sig: exit code $rc"
    if [ $cmd = report ]; then
      (cd "$work/rep" && sha256sum --quiet -c manifest.sha256) && ok || bad "report manifest after SIG$sig"
    fi
  fi
done
[ $stopped -gt 0 ] && ok || bad "no signal landed during report or verify: the test tested nothing"
echo "signals stopped $stopped of 6 report/verify commands"

# --- bad input ------------------------------------------------------------------------------
# --set[1] is the duration; the option under test is --set[2].
camp() { "$CMKF" campaign --set duration=10.0 --quiet --out "$work/out" "$@"; }
expect_error "runs 0" "<command line>:0" camp --runs 0
expect_error "runs -3" "<command line>:0" camp --runs -3
expect_error "campaign.runs=0" "--set\[2\]:1" camp --set campaign.runs=0
expect_error "shard 3/2" "<command line>:0" camp --shard 3/2
expect_error "shard 2/2" "<command line>:0" camp --shard 2/2
expect_error "shard abc" "<command line>:0" camp --shard abc
expect_error "shard 1/0" "<command line>:0" camp --shard 1/0
expect_error "shard -1/2" "<command line>:0" camp --shard=-1/2
expect_error "shard beyond chunks" "<command line>:0" camp --runs 8 --shard 2/3
expect_error "threads 0" "<command line>:0" camp --threads 0
expect_error "estimator list sharded" "<command line>:0" camp --set 'filter.estimator=["cm","ml"]' --shard 0/2
expect_error "estimator list unknown name" "--set\[2\]:1" camp --set 'filter.estimator=["cm","best"]'
expect_error "estimator list repeated" "--set\[2\]:1" camp --set 'filter.estimator=["ml","ml"]'

expect_error "record_every -1" "--set\[2\]:1" camp --set campaign.record_every=-1
expect_error "record_every 0" "--set\[2\]:1" camp --set campaign.record_every=0
expect_error "checkpoints beyond duration" "--set\[2\]:1" camp --set 'campaign.checkpoints=[5.0,20.0]'
expect_error "checkpoints unsorted" "--set\[2\]:1" camp --set 'campaign.checkpoints=[5.0,2.0]'
expect_error "checkpoint zero" "--set\[2\]:1" camp --set 'campaign.checkpoints=[0.0]'
expect_error "block below dt" "--set\[2\]:1" camp --set campaign.block=0.01
expect_error "raw_runs negative" "--set\[2\]:1" camp --set campaign.raw_runs=-1
expect_error "unknown campaign key" "--set\[2\]:1" camp --set campaign.rns=3
expect_error "model record_every off the cadence" "<configuration>:0" \
  "$CMKF" campaign "${model[@]}" --set campaign.record_every=4 --out "$work/out"
expect_error "model block off the cadence" "<configuration>:0" \
  "$CMKF" campaign "${model[@]}" --set campaign.block=10.0 --out "$work/out"
printf 'duration = 10.0\n[campaign]\nruns = 4\ncheckpoints = [1.0, 60.0]\n' > "$work/late.toml"
expect_error "checkpoints beyond duration (file)" ".*/late.toml:4" camp --scenario "$work/late.toml"
expect_error "missing --out" "<command line>:0" "$CMKF" campaign --runs 3
expect_error "seed not a number" "<command line>:0" camp --seed x
expect_error "merge unknown dir" ".*/nothing:0" "$CMKF" merge "$work/nothing" --out "$work/out"
expect_error "merge whole campaign" ".*/t1:0" "$CMKF" merge "$work/t1" --out "$work/out"
expect_error "merge overlapping shards" ".*/s1/\.chunks/chunk_[0-9]+\.bin:0" \
  "$CMKF" merge "$work/s0" "$work/s1" "$work/s1" --out "$work/out"
expect_error "merge missing shard" "<command line>:0" "$CMKF" merge "$work/s0" "$work/s2" --out "$work/out"
"$CMKF" campaign "${small[@]}" --set 'filter.S_v0=[3e-6,3e-6]' --shard 1/3 --quiet --out "$work/other1" \
  || bad "other campaign shard"
expect_error "merge different configurations" ".*/other1/\.chunks/config\.json:0" \
  "$CMKF" merge "$work/s0" "$work/other1" "$work/s2" --out "$work/out"
expect_error "merge into an input" "<command line>:0" "$CMKF" merge "$work/s0" "$work/s1" "$work/s2" --out "$work/s1"
# Existing campaigns: no overwrite without --resume; --resume with a changed configuration.
before=$(cd "$work/t1" && ls -A | sort | tr '\n' ' ')
expect_error "existing campaign without --resume" ".*/t1:0" "$CMKF" campaign "${small[@]}" --out "$work/t1"
expect_error "resume with changed config (complete)" ".*/t1/campaign\.json:0" \
  "$CMKF" campaign "${small[@]}" --set filter.tau=[100.0,100.0] --resume --out "$work/t1"
[ "$(cd "$work/t1" && ls -A | sort | tr '\n' ' ')" = "$before" ] && ok || bad "failed resume changed $work/t1"
same_outputs "$work/t2" "$work/t1" "outputs intact after refused resumes"
"$CMKF" campaign "${long[@]}" --out "$work/part" > /dev/null 2>&1 &
pid=$!
sleep 0.1
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
if [ -d "$work/part/.chunks" ] && [ ! -e "$work/part/campaign.json" ]; then
  expect_error "resume with changed config (partial)" ".*/part/\.chunks/config\.json:0" \
    "$CMKF" campaign "${long[@]}" --set campaign.record_every=5 --resume --out "$work/part"
  expect_error "resume with another shard" ".*/part/\.chunks/config\.json:0" \
    "$CMKF" campaign "${long[@]}" --shard 0/2 --resume --out "$work/part"
  [ ! -e "$work/part/ensemble.csv" ] && ok || bad "outputs after a refused resume"
fi

# Ranges checked before any run (nothing is written, not even .chunks/).
expect_error "runs 1 (not verifiable)" "<command line>:0" camp --runs 1
expect_error "runs beyond 2^64" "<command line>:0" camp --runs 99999999999999999999
expect_error "runs beyond 2^40" "<command line>:0" camp --runs 2199023255552
expect_error "seed -1" "<command line>:0" camp --seed -1
expect_error "chunk_runs 2^30" "--set\[2\]:1" camp --runs 10 --set campaign.chunk_runs=1073741824
expect_error "checkpoint 1e-300" "--set\[2\]:1" camp --set 'campaign.checkpoints=[1e-300]'
expect_error "duration 1e18" "--set\[1\]:1" "$CMKF" campaign --set duration=1e18 --quiet --out "$work/out"
expect_error "S_v 1e300" "--set\[2\]:1" camp --set 'truth.S_v=[1e300,1e300]'
expect_error "unknown command" "<command line>:0" "$CMKF" frobnicate
# Campaign-folder JSON that parses but has the wrong shape: located, exit 2 (was exit 3).
for shape in '[1,2]' '{"fingerprint": 5}'; do
  rm -rf "$work/sx"; cp -r "$work/s0" "$work/sx"
  printf '%s\n' "$shape" > "$work/sx/.chunks/config.json"
  expect_error "merge with config.json $shape" ".*/sx/\.chunks/config\.json:0" \
    "$CMKF" merge "$work/sx" "$work/s1" "$work/s2" --out "$work/out"
done
rm -rf "$work/tj"; cp -r "$work/t1" "$work/tj"; echo '[]' > "$work/tj/campaign.json"
expect_error "resume with campaign.json []" ".*/tj/campaign\.json:0" \
  "$CMKF" campaign "${small[@]}" --resume --out "$work/tj"

checks_summary
