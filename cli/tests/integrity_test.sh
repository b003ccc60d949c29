#!/usr/bin/env bash
# A verdict is shown only as the verdict of the data in its folder (docs/architecture.md,
# "Integrity"): every file a verdict depends on is recorded and checked by `cmkf verify`, a
# report (and a comparison) shows only the evidence that verify computes again from the checked
# data, and a command that rewrites a folder's data removes the evidence and report made from
# the old data.
#
#   bash integrity_test.sh CMKF_BINARY
set -u
CMKF=$1
# shellcheck source=../../cmake/tests/shell_checks.sh
source "${CMKF_SHELL_CHECKS:?run by ctest (cmkf_shell_checks_env)}"

# Runs a command that must be refused: exit 2 and one stderr line matching `pattern`.
refused() {  # name, pattern, command...
  local name=$1 pattern=$2
  shift 2
  "$@" > "$work/out.log" 2> "$work/err.log"
  local rc=$?
  if [ $rc -ne 2 ]; then
    bad "$name: exit code $rc, expected 2 ($(head -c 300 "$work/err.log"))"
  elif [ "$(wc -l < "$work/err.log")" -ne 1 ] || ! grep -Eq -- "$pattern" "$work/err.log"; then
    bad "$name: message '$(cat "$work/err.log")' does not match '$pattern'"
  else
    ok
  fi
}
edit_json() {  # file, python statement on d
  python3 -c "import json,sys; p=sys.argv[1]; d=json.load(open(p)); $2; json.dump(d,open(p,'w'),indent=2)" "$1"
}
report_outputs_absent() {  # dir, name
  local left=""
  for f in report.html report.md manifest.sha256 figures; do
    [ -e "$1/$f" ] && left="$left $f"
  done
  [ -z "$left" ] && ok || bad "$2: left$left"
}

# --- campaigns: 700 s, so that the first windows [600, ...] apply -------------------------------
camp() {  # out, seed
  "$CMKF" campaign --runs 4 --seed "$2" --set duration=700.0 --set campaign.raw_runs=1 --quiet \
    --out "$1" > /dev/null 2>&1
  local rc=$?
  [ $rc -le 1 ] || { echo "FAIL: campaign $1: exit code $rc"; exit 1; }
}
camp "$work/a" 3
camp "$work/b" 4
[ -s "$work/a/evidence.json" ] && [ -s "$work/a/report.html" ] && ok || bad "campaign a outputs"
grep -q '"format": "cmkf-evidence-4"' "$work/a/evidence.json" && ok || bad "evidence format"
grep -q '"judged"' "$work/a/evidence.json" && ok || bad "evidence records what it judged"
"$CMKF" report "$work/a" --quiet && ok || bad "report of an intact campaign"

# The verdict flipped, a test flipped, a p-value edited, evidence copied from another campaign.
cp "$work/a/evidence.json" "$work/a.evidence"
restore() { cp "$work/a.evidence" "$work/a/evidence.json"; }
verdict=$(python3 -c "import json; print(json.load(open('$work/a/evidence.json'))['verdict'])")
other=pass
[ "$verdict" = pass ] && other=fail
edit_json "$work/a/evidence.json" "d['verdict']='$other'"
refused "verdict flipped" "evidence\.json:0: .*not what cmkf verify computes" \
  "$CMKF" report "$work/a" --quiet
restore
edit_json "$work/a/evidence.json" \
  "t=[x for x in d['tests'] if x['applicable']][0]; t['passed']=not t['passed']"
refused "test flipped" "evidence\.json:0: .*/tests/" "$CMKF" report "$work/a" --quiet
restore
edit_json "$work/a/evidence.json" \
  "t=[x for x in d['tests'] if x['applicable']][0]; t['p_value']=0.5"
refused "p-value edited" "evidence\.json:0: .*not what cmkf verify computes" \
  "$CMKF" report "$work/a" --quiet
restore
edit_json "$work/a/evidence.json" "d['requirements'][0]['windows']=[[0, 1]]"
refused "requirement window edited" "evidence\.json:0: " "$CMKF" report "$work/a" --quiet
restore
edit_json "$work/a/evidence.json" "d['requirements_applied']['toml']+='\n# edited\n'"
refused "requirements text edited" "evidence\.json:0: .*SHA-256" "$CMKF" report "$work/a" --quiet
restore
cp "$work/b/evidence.json" "$work/a/evidence.json"
refused "evidence of another campaign" "a/evidence\.json:0: judged campaign\.json" \
  "$CMKF" report "$work/a" --quiet
refused "comparison with evidence of another campaign" "a/evidence\.json:0: judged" \
  "$CMKF" compare "$work/a" "$work/b" --out "$work/cmp" --quiet
[ -e "$work/cmp/comparison.json" ] && bad "comparison left" || ok
restore
"$CMKF" report "$work/a" --quiet && ok || bad "report after restore"

# campaign.json holds every record and is tied to run.json: edits are refused by verify.
cp "$work/a/campaign.json" "$work/a.campaign"
edit_json "$work/a/campaign.json" "d['model']['truth']['theta'][0]*=2"
refused "campaign.json truth.theta edited (verify)" \
  "a/run\.json:[0-9]+: this run\.json belongs to another campaign\.json" \
  "$CMKF" verify "$work/a" --quiet
refused "campaign.json truth.theta edited (report)" "a/run\.json:[0-9]+: " \
  "$CMKF" report "$work/a" --quiet
cp "$work/a.campaign" "$work/a/campaign.json"
edit_json "$work/a/campaign.json" "d['model']['checkpoints']=d['model']['checkpoints'][:1]"
refused "campaign.json checkpoints edited" "a/run\.json:[0-9]+: " "$CMKF" verify "$work/a" --quiet
cp "$work/a.campaign" "$work/a/campaign.json"

# A verify again makes new evidence: the report of the old one goes.
"$CMKF" verify "$work/a" --quiet --alpha 0.05
[ $? -le 1 ] && ok || bad "verify --alpha 0.05"
report_outputs_absent "$work/a" "verify after a report"
"$CMKF" report "$work/a" --quiet && ok || bad "report of evidence made with --alpha"
# Requirements from a file: the evidence carries their text, so the file may go.
python3 - "$work/req.toml" <<'EOF'
import sys
open(sys.argv[1], "w").write('''alpha_family = 0.01
[[requirement]]
id = "REQ-NIS-ONLY"
statement = "The innovations are consistent with their covariance."
method = "Monte Carlo"
check = "nis_window"
windows = [[600, 700]]
level = "0.01"
applies_to = "all"
''')
EOF
"$CMKF" verify "$work/a" --quiet --requirements "$work/req.toml"
[ $? -le 1 ] && ok || bad "verify --requirements FILE"
rm "$work/req.toml"
"$CMKF" report "$work/a" --quiet && ok || bad "report with the requirements file gone"

# --- a recording's estimate folder ---------------------------------------------------------------
"$CMKF" simulate --seed 7 --duration 700 --out "$work/sim" > /dev/null || bad "simulate"
"$CMKF" simulate --seed 8 --duration 700 --out "$work/sim8" > /dev/null || bad "simulate 8"
estimate() {  # sim folder
  "$CMKF" estimate --imu "$1/imu.csv" --fixes "$1/fixes.csv" --set 'filter.estimator="ml"' \
    --out "$work/e" --quiet
}
estimate "$work/sim" || bad "estimate"
[ -s "$work/e/run.json" ] && grep -q '"estimate_json_sha256"' "$work/e/run.json" && ok ||
  bad "estimate's run.json"
"$CMKF" verify "$work/e" --quiet
[ $? -le 1 ] && ok || bad "verify the estimate"
"$CMKF" report "$work/e" --quiet && ok || bad "report the estimate"
cp "$work/e/estimate.json" "$work/e.estimate"
edit_json "$work/e/estimate.json" "d['halves']['second']['S_v'][0]*=3"
refused "estimate.json halves edited" "e/run\.json:[0-9]+: this run\.json belongs to another" \
  "$CMKF" verify "$work/e" --quiet
cp "$work/e.estimate" "$work/e/estimate.json"
edit_json "$work/e/estimate.json" "d['S_v'][0]=5e-06"
refused "estimate.json S_v edited (report)" "e/run\.json:[0-9]+: " "$CMKF" report "$work/e" --quiet
cp "$work/e.estimate" "$work/e/estimate.json"
edit_json "$work/e/estimate.json" "d['estimator']='fixed'"
refused "estimate.json estimator edited" "e/run\.json:[0-9]+: " "$CMKF" verify "$work/e" --quiet
cp "$work/e.estimate" "$work/e/estimate.json"
rm "$work/e/run.json"
refused "estimate's run.json deleted" "e/run\.json:0: " "$CMKF" verify "$work/e" --quiet
# Estimating again into the verified and reported folder: the old evidence and report go.
estimate "$work/sim8" || bad "estimate again"
[ -e "$work/e/evidence.json" ] && bad "stale evidence.json kept" || ok
report_outputs_absent "$work/e" "estimate again"
refused "report without evidence" "e/evidence\.json:0: missing" "$CMKF" report "$work/e" --quiet
"$CMKF" verify "$work/e" --quiet
[ $? -le 1 ] && ok || bad "verify the new estimate"
"$CMKF" report "$work/e" --quiet && ok || bad "report the new estimate"

checks_summary integrity
