#!/usr/bin/env bash
# Every JSON file the program writes validates against its published schema (docs/schemas/,
# docs/schemas/README.md): small, fast instances of every command that writes JSON, then
# cmkf_schema_check --require-all on all of them (so each schema validates at least one file),
# and on the JSON test data that carry a format key. A key a writer adds without its schema
# fails here (the schemas have additionalProperties false wherever the keys are fixed).
#
#   bash schemas_test.sh CMKF_BINARY SCHEMA_CHECK_BINARY REPO_ROOT WORK_DIR
set -u
if [ $# -ne 4 ]; then
  echo "usage: bash $0 CMKF_BINARY SCHEMA_CHECK_BINARY REPO_ROOT WORK_DIR" >&2
  exit 2
fi
CMKF=$(readlink -f "$1")
CHECK=$(readlink -f "$2")
ROOT=$(readlink -f "$3")
work=$4
[ -x "$CMKF" ] || { echo "FAIL: no executable $CMKF"; exit 1; }
[ -x "$CHECK" ] || { echo "FAIL: no executable $CHECK"; exit 1; }
rm -rf "$work"
mkdir -p "$work"
work=$(readlink -f "$work")
start=$(date +%s)

step() {  # label, allowed exit codes (e.g. "0 1"), command...: a step that fails ends the test
  local label=$1 allowed=$2
  shift 2
  "$@" > "$work/$label.log" 2>&1
  local rc=$? a
  for a in $allowed; do [ "$rc" -eq "$a" ] && return 0; done
  echo "FAIL: $label: exit code $rc: $(head -c 800 "$work/$label.log")"
  exit 1
}

# --- a recording and its estimates (simulation.json, estimate.json, a recording's evidence) ---
step simulate 0 "$CMKF" simulate --seed 7 --duration 60 --out "$work/sim"
step simulate_drops 0 "$CMKF" simulate --seed 7 --duration 60 --drop-fixes 0.05 \
  --out "$work/sim_drops"
rec=(--imu "$work/sim/imu.csv" --fixes "$work/sim/fixes.csv")
step estimate 0 "$CMKF" estimate "${rec[@]}" --out "$work/est_seed" --quiet
# "vb" writes R_estimate; "fixed" null uncertainties with a note; --gate the gate object.
step estimate_vb 0 "$CMKF" estimate "${rec[@]}" --set 'filter.estimator="vb"' \
  --out "$work/est_vb" --quiet
step estimate_fixed 0 "$CMKF" estimate "${rec[@]}" --set 'filter.estimator="fixed"' \
  --out "$work/est_fixed" --quiet
step estimate_gate 0 "$CMKF" estimate "${rec[@]}" --gate 1e-3 \
  --out "$work/est_gate" --quiet
step estimate_gaps 0 "$CMKF" estimate --imu "$work/sim_drops/imu.csv" \
  --fixes "$work/sim_drops/fixes.csv" --set 'filter.estimator="ml"' --out "$work/est_gaps" --quiet
step verify_recording "0 1" "$CMKF" verify "$work/est_gate" --quiet
step verify_gaps "0 1" "$CMKF" verify "$work/est_gaps" --quiet
# A model file's recording with partial measurements (cmkf-model-simulation-1,
# cmkf-model-estimate-1) and its evidence.
step simulate_model 0 "$CMKF" simulate --scenario "$ROOT/models/gnss-10hz.toml" --seed 7 \
  --duration 60 --set "campaign.checkpoints=[30.0, 60.0]" --drop 0.3 --out "$work/sim_model"
step estimate_model 0 "$CMKF" estimate --scenario "$ROOT/models/gnss-10hz.toml" \
  --measurements "$work/sim_model/measurements.csv" --inputs "$work/sim_model/inputs.csv" \
  --gate 1e-3 --out "$work/est_model" --quiet
step verify_model "0 1" "$CMKF" verify "$work/est_model" --quiet
# The Allan deviation needs a static recording (no table motion) to find a white-noise region.
step simulate_static 0 "$CMKF" simulate --seed 3 --duration 120 --set truth.profile.radius=0.0 \
  --out "$work/static"
step allan 0 "$CMKF" allan --imu "$work/static/imu.csv" --tau 1.5 --out "$work/allan" --quiet

# --- campaigns: the seed, a model file, a paired comparison, shards and their merge ----------
small=(--runs 4 --seed 3 --set duration=10.0 --set 'campaign.checkpoints=[5.0, 10.0]'
  --set campaign.raw_runs=2 --quiet)
step campaign "0 1" "$CMKF" campaign "${small[@]}" --out "$work/camp"
step campaign_model "0 1" "$CMKF" campaign --scenario "$ROOT/models/gnss-10hz.toml" --runs 4 \
  --seed 3 --set duration=20.0 --set "campaign.checkpoints=[10.0, 20.0]" --set campaign.raw_runs=1 \
  --quiet --out "$work/camp_model"
step campaign_paired "0 1" "$CMKF" campaign "${small[@]}" \
  --set 'filter.estimator=["fixed","ml"]' --out "$work/paired"
for k in 0 1; do
  step "shard$k" "0 1" "$CMKF" campaign "${small[@]}" --set campaign.chunk_runs=2 \
    --shard "$k/2" --no-verify --no-report --out "$work/shards/s$k"
done
step merge 0 "$CMKF" merge "$work/shards/s0" "$work/shards/s1" --out "$work/merged" --quiet
step verify_merged "0 1" "$CMKF" verify "$work/merged" --quiet

# --- plan and the power study's summary --------------------------------------------------------
step plan 0 "$CMKF" plan --set 'filter.estimator="fixed"' --set 'filter.S_v0=[1e-6,1e-6]' \
  --set 'filter.R_diag=[2e-8,2e-6,2e-8,2e-6]' --set duration=1200 --runs 10 \
  --out "$work/plan" --quiet
mkdir -p "$work/power-in"
{
  echo "class,magnitude,label,seed,runs,duration,failed"
  for s in 1 2 3 4; do echo "correct,1,correct filter,$s,20,600,0"; done
  for m in 0.5 2; do
    for s in 1 2 3 4; do echo "R,$m,R x$m,$s,20,600,$((s % 2))"; done
  done
} > "$work/power-in/results.csv"
step power 0 "$CMKF" power-summary "$work/power-in/results.csv" --out "$work/power"

# Each kind of file was written (a command that silently wrote nothing would shrink the check).
for f in sim/simulation.json est_seed/estimate.json est_vb/estimate.json est_gate/evidence.json \
  sim_model/simulation.json est_model/estimate.json est_model/evidence.json \
  allan/allan.json camp/campaign.json camp/run.json camp/evidence.json camp_model/evidence.json \
  paired/comparison.json shards/s0/.chunks/config.json merged/run.json plan/plan.json \
  power/power.json; do
  [ -s "$work/$f" ] || { echo "FAIL: $f was not written"; exit 1; }
done
grep -q '"R_estimate"' "$work/est_vb/estimate.json" || { echo "FAIL: no R_estimate"; exit 1; }
grep -q '"merged_from"' "$work/merged/run.json" || { echo "FAIL: no merged_from"; exit 1; }

# --- every JSON file written, and the test data that carry a format key ------------------------
mapfile -d '' outputs < <(find "$work" -name '*.json' -type f -print0 | LC_ALL=C sort -z)
data=()
for f in "$ROOT"/montecarlo/tests/data/*/*.json "$ROOT"/format/fuzz/seeds/json/*.json; do
  [ -f "$f" ] && grep -q '"format"' "$f" && data+=("$f")
done
echo "checking ${#outputs[@]} written JSON files and ${#data[@]} test data files"
"$CHECK" --require-all --format-of simulation.json=cmkf-simulation-2 \
  --format-of config.json=cmkf-chunks-5 "$ROOT/docs/schemas" "${outputs[@]}" "${data[@]}"
rc=$?
elapsed=$(($(date +%s) - start))
echo "schemas_test: $elapsed s"
if [ $rc -ne 0 ]; then
  echo "FAIL: cmkf_schema_check exit code $rc (outputs kept in $work)"
  exit 1
fi

# The check can fail: a key the schema does not list, at the top and deep inside, is refused.
mkdir -p "$work/mutants"
sed '0,/{/s//{\n  "unexpected_key": 1,/' "$work/camp/campaign.json" > "$work/mutants/campaign.json"
sed '0,/"samples"/s//"unexpected_key": 1, "samples"/' "$work/est_seed/estimate.json" \
  > "$work/mutants/estimate.json"
"$CHECK" "$ROOT/docs/schemas" "$work/mutants/campaign.json" "$work/mutants/estimate.json" \
  > "$work/mutants.log" 2>&1
rc=$?
if [ $rc -ne 1 ] || ! grep -q 'campaign.json: /unexpected_key: ' "$work/mutants.log" ||
  ! grep -q 'estimate.json: /halves/first/unexpected_key: ' "$work/mutants.log"; then
  echo "FAIL: an unlisted key was not refused (exit code $rc): $(cat "$work/mutants.log")"
  exit 1
fi
# ... and so can the checker's other refusals: no format, an unknown format, unused schemas.
echo '{"a": 1}' > "$work/mutants/no_format.json"
echo '{"format": "cmkf-nothing-1"}' > "$work/mutants/unknown.json"
expect_refusal() {  # what, expected output, checker arguments...
  local what=$1 want=$2
  shift 2
  "$CHECK" "$@" > "$work/refusal.log" 2>&1
  local rc=$?
  if [ $rc -ne 1 ] || ! grep -qF -- "$want" "$work/refusal.log"; then
    echo "FAIL: $what: exit code $rc, expected 1 and '$want': $(cat "$work/refusal.log")"
    exit 1
  fi
}
expect_refusal "no format key" 'no_format.json: /: no string "format" key' "$ROOT/docs/schemas" \
  "$work/mutants/no_format.json"
expect_refusal "unknown format" 'unknown.json: /format: no schema' "$ROOT/docs/schemas" \
  "$work/mutants/unknown.json"
expect_refusal "--require-all" 'cmkf-plan-2.schema.json: validated no file' --require-all \
  "$ROOT/docs/schemas" "$work/camp/campaign.json"
echo "PASS"
