#!/usr/bin/env bash
# End-to-end checks of the `cmkf` CLI: simulate -> estimate works and is reproducible, and every
# kind of bad input ends with exit code 2, exactly one stderr line
# `cmkf: error: FILE:LINE: ...`, and no output file left that looks complete.
set -u
CMKF=$1
REF=$2
# shellcheck source=../../cmake/tests/shell_checks.sh
source "${CMKF_SHELL_CHECKS:?run by ctest (cmkf_shell_checks_env)}"

# --- happy path -------------------------------------------------------------------------
"$CMKF" --help >/dev/null || bad "--help"
"$CMKF" simulate --seed 7 --duration 60 --out "$work/sim" || bad "simulate"
"$CMKF" simulate --seed 7 --duration 60 --out "$work/sim2" || bad "simulate again"
for f in imu.csv fixes.csv truth.csv; do
  cmp -s "$work/sim/$f" "$work/sim2/$f" && ok || bad "simulate not reproducible: $f"
done
[ "$(wc -l < "$work/sim/imu.csv")" -eq 601 ] && ok || bad "imu.csv rows"
[ "$(wc -l < "$work/sim/fixes.csv")" -eq 602 ] && ok || bad "fixes.csv rows"
grep -q '"seed": 7' "$work/sim/simulation.json" && ok || bad "seed recorded"
"$CMKF" simulate --seed 8 --duration 60 --out "$work/sim3" >/dev/null
cmp -s "$work/sim/imu.csv" "$work/sim3/imu.csv" && bad "different seeds, same data" || ok
"$CMKF" estimate --imu "$work/sim/imu.csv" --fixes "$work/sim/fixes.csv" --out "$work/est" \
  > "$work/est.out" || bad "estimate"
grep -q '"estimator": "cm"' "$work/est/estimate.json" && ok || bad "estimate.json estimator"
# The old name of covariance matching, "seed" (docs/cli.md, "Estimator names"): read as "cm",
# with one note (none with --quiet), the same numbers and "cm" recorded.
"$CMKF" estimate --imu "$work/sim/imu.csv" --fixes "$work/sim/fixes.csv" --out "$work/est_old" \
  --set 'filter.estimator="seed"' > /dev/null 2> "$work/est_old.err" || bad "estimate \"seed\""
[ "$(cat "$work/est_old.err")" = 'cmkf: note: filter.estimator "seed" is the old name of "cm" (covariance matching); it runs as "cm"' ] \
  && ok || bad "estimate \"seed\": not one note: $(cat "$work/est_old.err")"
grep -q '"estimator": "cm"' "$work/est_old/estimate.json" && ok || bad "\"seed\" not recorded as cm"
python3 -c 'import json, sys; assert json.load(open(sys.argv[1]))["config"]["filter"]["estimator"] == "cm"' \
  "$work/est_old/estimate.json" && ok || bad "estimate.json config: not \"cm\""
cmp -s "$work/est/history.csv" "$work/est_old/history.csv" \
  && cmp -s "$work/est/innovations.csv" "$work/est_old/innovations.csv" && ok \
  || bad "\"seed\" and \"cm\" estimated differently"
"$CMKF" estimate --imu "$work/sim/imu.csv" --fixes "$work/sim/fixes.csv" --out "$work/est_oldq" \
  --set 'filter.estimator="seed"' --quiet > /dev/null 2> "$work/est_oldq.err" || bad "estimate --quiet"
[ -s "$work/est_oldq.err" ] && bad "--quiet printed: $(cat "$work/est_oldq.err")" || ok
grep -q '"samples": 599' "$work/est/estimate.json" && ok || bad "estimate.json samples"
grep -q 'S_v = \[' "$work/est.out" && ok || bad "estimate prints S_v"
[ "$(wc -l < "$work/est/history.csv")" -eq 602 ] && ok || bad "history.csv rows"
"$CMKF" estimate --imu "$work/sim/imu.csv" --fixes "$work/sim/fixes.csv" --out "$work/estf" \
  --set 'filter.estimator="fixed"' --quiet || bad "estimate fixed"
grep -q '"estimator": "fixed"' "$work/estf/estimate.json" && ok || bad "fixed estimator"
"$CMKF" estimate --imu "$work/sim/imu.csv" --fixes "$work/sim/fixes.csv" --out "$work/estm" \
  --set 'filter.estimator="ml"' --quiet || bad "estimate ml"
grep -q '"estimator": "ml"' "$work/estm/estimate.json" && ok || bad "ml estimator"
grep -q '"R_estimate"' "$work/estm/estimate.json" && bad "ml reported an R estimate" || ok
# The estimate's uncertainty: "ml" its Cramer-Rao bound, "cm" its larger covariance-matching
# spread, each with a 95% interval around the estimate; "fixed" estimates nothing.
python3 - "$work/est/estimate.json" "$work/estm/estimate.json" "$work/estf/estimate.json" <<'PY' && ok || bad "estimate uncertainty"
import json, sys
cm, ml, fixed = (json.load(open(p)) for p in sys.argv[1:])
for j in (cm, ml):
    for a in range(2):
        lo, hi = j["S_v_ci95"][a]
        assert lo < j["S_v"][a] < hi and abs((hi - lo) / 2 / 1.959963984540054 - j["S_v_sd"][a]) < 1e-12 * hi
assert ml["S_v_sd"] == ml["S_v_crb_sd"]
assert all(s > c for s, c in zip(cm["S_v_sd"], cm["S_v_crb_sd"]))
assert fixed["S_v_sd"] is None and fixed["S_v_ci95"] is None and "uncertainty_note" in fixed
PY
for e in gls als sage_husa vb; do
  "$CMKF" estimate --imu "$work/sim/imu.csv" --fixes "$work/sim/fixes.csv" --out "$work/est_$e" \
    --set "filter.estimator=\"$e\"" --quiet || bad "estimate $e"
  grep -q "\"estimator\": \"$e\"" "$work/est_$e/estimate.json" && ok || bad "$e estimator"
done
# VB estimates R as well: its last 4x4 estimate is in estimate.json.
grep -q '"R_estimate"' "$work/est_vb/estimate.json" && ok || bad "vb: no R_estimate"
# A multi-rate recording: a 100 Hz IMU with 10 Hz fixes (the same-rate recording's truth and
# fixes, thinned). One history row per fix, the IMU rows all used, the files' hashes recorded.
"$CMKF" simulate --seed 7 --duration 60 --set dt=0.01 --fix-every 10 --out "$work/mr" ||
  bad "simulate --fix-every"
[ "$(wc -l < "$work/mr/imu.csv")" -eq 6001 ] && ok || bad "multi-rate imu.csv rows"
[ "$(wc -l < "$work/mr/fixes.csv")" -eq 602 ] && ok || bad "multi-rate fixes.csv rows"
for e in ml cm fixed; do
  "$CMKF" estimate --imu "$work/mr/imu.csv" --fixes "$work/mr/fixes.csv" --out "$work/mr_$e" \
    --set "filter.estimator=\"$e\"" --quiet || bad "multi-rate estimate $e"
  [ "$(wc -l < "$work/mr_$e/history.csv")" -eq 602 ] && ok || bad "multi-rate $e history rows"
done
python3 - "$work/mr_ml/estimate.json" "$(sha256sum < "$work/mr/imu.csv" | cut -d' ' -f1)" <<'PY' && ok || bad "multi-rate estimate.json"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["measure_every"] == 10 and j["steps"] == 6000 and j["measurements"] == 600, j
assert abs(j["dt"] - 0.01) < 1e-12, j["dt"]
assert j["imu_sha256"] == sys.argv[2], (j["imu_sha256"], sys.argv[2])
assert all(lo < s < hi for s, (lo, hi) in zip(j["S_v"], j["S_v_ci95"])), j["S_v_ci95"]
PY
# `cmkf verify` on a recording's estimate folder: the correct filter passes (exit 0), a fix
# noise held at twice the truth's fails (exit 1); each writes evidence.json beside the estimate.
"$CMKF" simulate --seed 7 --duration 1200 --out "$work/rec" > /dev/null || bad "simulate 1200 s"
fixed=(--set 'filter.estimator="fixed"' --set 'filter.S_v0=[1e-6,1e-6]')
"$CMKF" estimate --imu "$work/rec/imu.csv" --fixes "$work/rec/fixes.csv" "${fixed[@]}" \
  --out "$work/rec_ok" --quiet || bad "estimate for verify"
"$CMKF" verify "$work/rec_ok" --quiet && ok || bad "verify: correct filter on a recording"
grep -q '"model_kind": "recording"' "$work/rec_ok/evidence.json" && ok || bad "recording evidence"
"$CMKF" estimate --imu "$work/rec/imu.csv" --fixes "$work/rec/fixes.csv" "${fixed[@]}" \
  --set 'filter.R_diag=[2e-8,2e-6,2e-8,2e-6]' --out "$work/rec_bad" --quiet || bad "estimate R x2"
"$CMKF" verify "$work/rec_bad" --quiet
[ $? -eq 1 ] && ok || bad "verify: R x2 on a recording not rejected"
# The recording's auditor report: the verdict, the four figures, a manifest that checks.
"$CMKF" report "$work/rec_bad" --quiet || bad "report on a recording"
grep -q 'VERDICT: FAIL' "$work/rec_bad/report.html" && ok || bad "recording report verdict"
for f in innovations recording_nis recording_whiteness recording_estimate recording_allan; do
  [ -s "$work/rec_bad/figures/$f.svg" ] && ok || bad "recording report figure $f"
done
(cd "$work/rec_bad" && sha256sum --quiet -c manifest.sha256) && ok || bad "recording manifest"
grep -q 'Allan N² axis x' "$work/rec_bad/report.html" && ok || bad "recording report: Allan N^2"
# Missing fixes (docs/math.md, "Missing and edited measurements"): the multi-rate recording
# without fix 3 and fixes 198..207 keeps its grid of 10 IMU rows with 11 epochs missing; the
# estimators that skip an epoch run through the gaps.
mkdir -p "$work/gap"
cp "$work/mr/imu.csv" "$work/gap/"
sed '5d;200,209d' "$work/mr/fixes.csv" > "$work/gap/fixes.csv"
for e in cm ml; do
  "$CMKF" estimate --imu "$work/gap/imu.csv" --fixes "$work/gap/fixes.csv" --out "$work/gap_$e" \
    --set "filter.estimator=\"$e\"" --quiet || bad "estimate with gaps: $e"
done
python3 - "$work/gap_ml/estimate.json" "$work/gap_cm/estimate.json" <<'PY' && ok || bad "estimate with gaps"
import json, sys
for p in sys.argv[1:]:
    j = json.load(open(p))
    assert j["missing_fixes"] == 11 and j["measurements"] == 589, (p, j["missing_fixes"])
    assert j["measure_every"] == 10 and j["steps"] == 6000, p
    assert j["edited_fixes"] == 0 and j["gate"] is None, p
    assert j["samples"] > 0, p
PY
# Dropouts drawn by `cmkf simulate --drop-fixes`: the same IMU rows and truth, the fixes a
# subset of those without dropouts (first and last kept), about 20% of the others left out.
"$CMKF" simulate --seed 7 --duration 60 --set dt=0.01 --fix-every 10 --drop-fixes 0.2 \
  --out "$work/mr_drop" > /dev/null || bad "simulate --drop-fixes"
cmp -s "$work/mr/imu.csv" "$work/mr_drop/imu.csv" && cmp -s "$work/mr/truth.csv" "$work/mr_drop/truth.csv" \
  && ok || bad "--drop-fixes changed the IMU rows or the truth"
python3 - "$work/mr/fixes.csv" "$work/mr_drop/fixes.csv" <<'PY' && ok || bad "--drop-fixes: the fixes kept"
import sys
full, kept = (open(p).read().splitlines() for p in sys.argv[1:])
assert kept[:2] == full[:2] and kept[-1] == full[-1], "first or last fix dropped"
assert set(kept) <= set(full) and kept == sorted(kept, key=full.index), "not a subset in order"
# 599 droppable fixes, each kept with probability 0.8: 479 +- 9.8; +-5 sd.
assert 430 <= len(kept) - 3 <= 530, len(kept)
PY
"$CMKF" estimate --imu "$work/mr_drop/imu.csv" --fixes "$work/mr_drop/fixes.csv" \
  --set 'filter.estimator="ml"' --out "$work/mr_drop_ml" --quiet || bad "estimate with dropouts"
python3 - "$work/mr_drop_ml/estimate.json" "$work/mr_drop/fixes.csv" <<'PY' && ok || bad "dropouts: missing_fixes"
import json, sys
j = json.load(open(sys.argv[1]))
kept = len(open(sys.argv[2]).read().splitlines()) - 1
assert j["missing_fixes"] == 601 - kept and j["measurements"] == kept - 1, (j["missing_fixes"], kept)
PY
expect_gap() {
  "$CMKF" estimate --imu "$work/gap/imu.csv" --fixes "$work/gap/fixes.csv" --out "$work/out" \
    --set 'filter.estimator="gls"'
}
# The same-rate 1200-s recording with fixes removed (a grid of one IMU row): the correct filter
# still passes `cmkf verify`, which records the gaps in its evidence.
mkdir -p "$work/rec_gap"
cp "$work/rec/imu.csv" "$work/rec_gap/"
sed '300d;5000,5020d;9000d' "$work/rec/fixes.csv" > "$work/rec_gap/fixes.csv"
"$CMKF" estimate --imu "$work/rec_gap/imu.csv" --fixes "$work/rec_gap/fixes.csv" "${fixed[@]}" \
  --out "$work/rec_gap_ok" --quiet || bad "estimate same-rate with gaps"
"$CMKF" verify "$work/rec_gap_ok" --quiet && ok || bad "verify: correct filter with gaps"
grep -q '"missing_fixes": 23' "$work/rec_gap_ok/evidence.json" && ok || bad "evidence: missing fixes"
# The innovation gate: one fix 1 m off (its sd is 1e-4 m) is edited, listed in innovations.csv,
# estimate.json and the evidence, and shown in the report; the verdict still sees it (exit 1: at 800 s it lies in the requirements' windows).
mkdir -p "$work/rec_outlier"
cp "$work/rec/imu.csv" "$work/rec_outlier/"
awk -F, -v OFS=, -v OFMT=%.17g 'NR == 8001 { $2 = $2 + 1.0 } { print }' "$work/rec/fixes.csv" \
  > "$work/rec_outlier/fixes.csv"
"$CMKF" estimate --imu "$work/rec_outlier/imu.csv" --fixes "$work/rec_outlier/fixes.csv" \
  "${fixed[@]}" --gate 1e-6 --out "$work/rec_gate" --quiet || bad "estimate with a gate"
python3 - "$work/rec_gate" <<'PY' && ok || bad "gate: the edited fix"
import csv, json, sys
d = sys.argv[1]
j = json.load(open(d + "/estimate.json"))
assert j["edited_fixes"] == 1 and abs(j["edited_t"][0] - 799.9) < 1e-9, j["edited_t"]
assert j["gate"]["probability"] == 1e-6 and j["gate"]["threshold"] > 30, j["gate"]
rows = [r for r in csv.DictReader(open(d + "/innovations.csv")) if r["edited"] == "1"]
assert len(rows) == 1 and abs(float(rows[0]["t"]) - 799.9) < 1e-9 and float(rows[0]["nis"]) > 1e6, rows
PY
"$CMKF" verify "$work/rec_gate" --quiet
[ $? -eq 1 ] && ok || bad "verify: an outlier edited by the gate is still a finding"
grep -q '"edited_fixes": 1' "$work/rec_gate/evidence.json" && ok || bad "evidence: edited fixes"
"$CMKF" report "$work/rec_gate" --quiet || bad "report with an edited fix"
grep -q 'Missing and edited fixes' "$work/rec_gate/report.html" && grep -q '799.9' "$work/rec_gate/report.html" \
  && ok || bad "report: the edited fix is not listed"
# A gate that edits no fix changes no number: the same filter runs, gate or not (the estimate,
# history.csv and innovations.csv the same bytes; estimate.json differs only in its gate entry).
for e in cm ml; do
  "$CMKF" estimate --imu "$work/rec/imu.csv" --fixes "$work/rec/fixes.csv" \
    --set "filter.estimator=\"$e\"" --out "$work/nogate_$e" --quiet || bad "estimate $e"
  "$CMKF" estimate --imu "$work/rec/imu.csv" --fixes "$work/rec/fixes.csv" \
    --set "filter.estimator=\"$e\"" --gate 1e-12 --out "$work/gate_$e" --quiet || bad "gate $e"
  cmp -s "$work/nogate_$e/innovations.csv" "$work/gate_$e/innovations.csv" \
    && cmp -s "$work/nogate_$e/history.csv" "$work/gate_$e/history.csv" && ok \
    || bad "$e: a gate that edited nothing changed the innovations or the history"
  python3 - "$work/nogate_$e/estimate.json" "$work/gate_$e/estimate.json" <<'PY' && ok || bad "$e: gate changed the estimate"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
assert b["edited_fixes"] == 0 and b["gate"]["probability"] == 1e-12, b["gate"]
assert b["halves"]["first"]["edited_fixes"] == 0, b["halves"]["first"]
# The second half's filter starts afresh from the middle fix and applies the gate too: the
# fixes it edits are counted there, and only then may its estimate differ.
if b["halves"]["second"]["edited_fixes"] > 0:
    assert b["halves"]["second"]["samples"] < a["halves"]["second"]["samples"]
    a["halves"].pop("second"), b["halves"].pop("second")
for k in ("gate", "config", "files"):
    a.pop(k), b.pop(k)
assert a == b, [k for k in a if a[k] != b.get(k)]
PY
done

# --- bad input --------------------------------------------------------------------------
mk() { mkdir -p "$work/in"; cp "$work/sim/imu.csv" "$work/sim/fixes.csv" "$work/in/"; }
est() { "$CMKF" estimate --imu "$work/in/imu.csv" --fixes "$work/in/fixes.csv" --out "$work/out" "$@"; }
expect_error "gaps: an estimator that cannot skip an epoch" ".*/gap/fixes.csv:5" expect_gap
expect_error "--drop-fixes out of range" "<command line>:0" \
  "$CMKF" simulate --seed 1 --duration 10 --drop-fixes 1 --out "$work/out"
expect_error "--gate out of range" "<command line>:0" \
  "$CMKF" estimate --imu "$work/rec/imu.csv" --fixes "$work/rec/fixes.csv" --gate 0 --out "$work/out"
expect_error "--gate with an estimator that cannot skip" "<command line>:0" \
  "$CMKF" estimate --imu "$work/rec/imu.csv" --fixes "$work/rec/fixes.csv" --gate 1e-3 \
  --set 'filter.estimator="als"' --out "$work/out"
# The IMU file the estimate was made from, changed since: refused at that file.
cp -r "$work/rec_bad" "$work/rec_imu" && cp -r "$work/rec" "$work/rec_moved"
sed -i "s|$work/rec/imu.csv|$work/rec_moved/imu.csv|" "$work/rec_imu/estimate.json"
# (run.json tied to the edited estimate.json, and the evidence judging it, as a tool that moved
# the IMU file and re-estimated would leave them, so that the check of the IMU file is reached)
retie() {
  python3 - "$1" <<'PY'
import hashlib, json, sys
d = sys.argv[1]
r = json.load(open(d + "/run.json"))
r["estimate_json_sha256"] = hashlib.sha256(open(d + "/estimate.json", "rb").read()).hexdigest()
json.dump(r, open(d + "/run.json", "w"), indent=2)
PY
}
retie "$work/rec_imu"
"$CMKF" verify "$work/rec_imu" --quiet > /dev/null
sed -i '50s/,\([0-9]\)/,1\1/; 50s/,-/,-1/' "$work/rec_moved/imu.csv"
expect_error "report: the IMU file changed" ".*/rec_moved/imu.csv:0" "$CMKF" report "$work/rec_imu" --quiet
mkdir -p "$work/rec_noev" && cp "$work/rec_ok"/{estimate.json,run.json,history.csv,innovations.csv} "$work/rec_noev/"
expect_error "report: a recording not verified" ".*/rec_noev/evidence.json:0" \
  "$CMKF" report "$work/rec_noev" --quiet
cp -r "$work/rec_ok" "$work/rec_altered"
sed -i '100s/^\([0-9.]*\),[0-9]/\1,9/' "$work/rec_altered/innovations.csv"
expect_error "verify: an altered innovations.csv" ".*/rec_altered/innovations.csv:0" \
  "$CMKF" verify "$work/rec_altered" --quiet
expect_error "simulate --fix-every not dividing" "<command line>:0" "$CMKF" simulate --seed 1 \
  --duration 60 --fix-every 7 --out "$work/out"

mk; sed -i '1s/.*/t,dvx,dvy/' "$work/in/imu.csv"
expect_error "wrong header" ".*/in/imu.csv:1" est
mk; sed -i '5s/^\([^,]*\),[^,]*,/\1,abc,/' "$work/in/imu.csv"
expect_error "non-numeric cell" ".*/in/imu.csv:5" est
mk; sed -i '7s/^\([^,]*\),[^,]*,/\1,nan,/' "$work/in/fixes.csv"
expect_error "NaN cell" ".*/in/fixes.csv:7" est
mk; sed -i '9s/^\([^,]*\),[^,]*,/\1,inf,/' "$work/in/fixes.csv"
expect_error "Inf cell" ".*/in/fixes.csv:9" est
mk; sed -i '10s/^[^,]*,/0.3,/' "$work/in/imu.csv"
expect_error "non-monotonic time" ".*/in/imu.csv:10" est
mk; sed -i '10s/^[^,]*,/0.8123,/' "$work/in/fixes.csv"
expect_error "non-uniform time" ".*/in/fixes.csv:10" est
mk; sed -i '12s/,[^,]*$//' "$work/in/fixes.csv"
expect_error "missing cell" ".*/in/fixes.csv:12" est
mk; expect_error "estimator list" "<configuration>:0" est --set 'filter.estimator=["cm","ml"]'
mk; sed -i '$d' "$work/in/fixes.csv"; sed -i '$d' "$work/in/fixes.csv"
expect_error "too few fixes" ".*/in/fixes.csv:[0-9]+" est
expect_error "missing file" ".*/nonexistent.csv:0" "$CMKF" estimate --imu "$work/nonexistent.csv" --fixes "$work/in/fixes.csv" --out "$work/out"
mk
expect_error "unknown --set key" "--set\[1\]:1" est --set filter.bogus=1
expect_error "wrong --set type" "--set\[1\]:1" est --set 'filter.tau="long"'
expect_error "wrong --set length" "--set\[2\]:1" est --set filter.tau=[1,1] --set filter.R_diag=[1,2]
expect_error "non-PD R" "--set\[1\]:1" est --set filter.R_diag=[1e-8,-1e-6,1e-8,1e-6]
expect_error "bad --set syntax" "--set\[1\]:1" est --set filter.tau
expect_error "unknown estimator" "--set\[1\]:1" est --set 'filter.estimator="magic"'
printf 'dt = 0.1\n[filter]\ntau = [3600.0, 3600.0]\nsigma = 3\n' > "$work/bad.toml"
expect_error "unknown key in config" ".*/bad.toml:4" est --config "$work/bad.toml"
printf '[filter\n' > "$work/broken.toml"
expect_error "TOML syntax error" ".*/broken.toml:1" est --config "$work/broken.toml"
printf '[filter]\nsigma_ss = [1e-3, 0.0]\n' > "$work/zero.toml"
expect_error "zero sigma_ss" ".*/zero.toml:2" est --config "$work/zero.toml"
expect_error "unknown option" "<command line>:0" "$CMKF" estimate --bogus
expect_error "missing required option" "<command line>:0" "$CMKF" simulate --out "$work/out"
expect_error "negative duration" "<command line>:0" "$CMKF" simulate --seed 1 --duration -5 --out "$work/out"
expect_error "non-numeric seed" "<command line>:0" "$CMKF" simulate --seed abc --out "$work/out"
expect_error "scenario unknown key" "--set\[1\]:1" "$CMKF" simulate --seed 1 --set truth.S_vx=1 --out "$work/out"
expect_error "missing scenario" ".*/none.toml:0" "$CMKF" simulate --seed 1 --scenario "$work/none.toml" --out "$work/out"
# Options and keys that used to be accepted (or crash, or be located wrongly).
expect_error "seed -1" "<command line>:0" "$CMKF" simulate --seed -1 --out "$work/out"
expect_error "run -1" "<command line>:0" "$CMKF" simulate --seed 1 --run -1 --out "$work/out"
expect_error "seed beyond 2^63" "<command line>:0" "$CMKF" simulate --seed 9223372036854775808 --out "$work/out"
expect_error "bad --set replaced by --duration" "--set\[1\]:1" \
  "$CMKF" simulate --seed 1 --duration 60 --set duration=-5 --out "$work/out"
expect_error "--duration too short" "<command line>:0" "$CMKF" simulate --seed 1 --duration 0.1 --out "$work/out"
expect_error "--set with a line break" "--set\[1\]:1" "$CMKF" simulate --seed 1 --set $'dt=0.1\nbogus=1' --out "$work/out"
expect_error "profile period 1e-300" "--set\[1\]:1" "$CMKF" simulate --seed 1 --set truth.profile.period=1e-300 --out "$work/out"
mkdir -p "$work/dirscenario"
expect_error "directory as scenario" ".*/dirscenario:0" "$CMKF" simulate --seed 1 --scenario "$work/dirscenario" --out "$work/out"
mk; expect_error "directory as config" ".*/dirscenario:0" est --config "$work/dirscenario"
expect_error "unknown command" "<command line>:0" "$CMKF" frobnicate
# A control byte in the input is printed escaped: the message stays one whole line.
expect_error "control byte in a key" "--set\[1\]:1" "$CMKF" simulate --seed 1 --set $'truth.S_v\x01x=1' --out "$work/out"
grep -q 'x01' "$work/stderr" && ok || bad "control byte not escaped: $(cat "$work/stderr")"

# --- the reference recording --------------------------------------------------------------
"$CMKF" estimate --imu "$REF/imu.csv" --fixes "$REF/fixes.csv" --set 'filter.estimator="cm"' \
  --out "$work/ref" --quiet || bad "reference estimate"
grep -q '"samples": 17999' "$work/ref/estimate.json" && ok || bad "reference samples"

# A model file's recording (docs/model-files.md, "Recordings"): simulate writes its own files,
# estimate reads them, never the seed's imu.csv and fixes.csv.
model="$(cd "$(dirname "$0")/../.." && pwd)/models/gnss-10hz.toml"
"$CMKF" simulate --scenario "$model" --seed 1 --drop 0.3 --out "$work/mrec" > /dev/null &&
  [ -s "$work/mrec/measurements.csv" ] && [ -s "$work/mrec/inputs.csv" ] && ok ||
  bad "simulate on a model file"
"$CMKF" estimate --scenario "$model" --measurements "$work/mrec/measurements.csv" \
  --inputs "$work/mrec/inputs.csv" --out "$work/mest" --quiet && ok || bad "estimate a model file"
"$CMKF" verify "$work/mest" --quiet && ok || bad "verify a model file's recording"
"$CMKF" report "$work/mest" --quiet && [ -s "$work/mest/report.html" ] && ok ||
  bad "report a model file's recording"
mk; expect_error "estimate a model file with the seed's files" ".*/models/gnss-10hz.toml:0" est --config "$model"

# --- cmkf allan -----------------------------------------------------------------------------
# A static recording (no table motion): N^2 within a few percent of the truth's S_v = 1e-6.
"$CMKF" simulate --seed 3 --duration 1200 --set truth.profile.radius=0.0 --out "$work/static" \
  > /dev/null || bad "static simulate"
"$CMKF" allan --imu "$work/static/imu.csv" --tau 1.5 --out "$work/allan" --quiet || bad "allan"
for f in allan.json allan.csv allan.svg; do [ -s "$work/allan/$f" ] && ok || bad "allan: no $f"; done
python3 - "$work/allan/allan.json" <<'PY' && ok || bad "allan N^2 against S_v"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["format"] == "cmkf-allan-1" and len(j["imu_sha256"]) == 64
assert abs(j["tau"][j["m"].index(15)] - 1.5) < 1e-12
for n2 in j["N_squared"]:
    assert abs(n2 / 1e-6 - 1) < 0.05, n2
PY
mk; sed -i '1s/.*/t,ax,ay/' "$work/in/imu.csv"
expect_error "allan: wrong header" ".*/in/imu.csv:1" "$CMKF" allan --imu "$work/in/imu.csv" --out "$work/out"
mk; sed -i '5s/.*/0.4,abc,0/' "$work/in/imu.csv"
expect_error "allan: non-numeric cell" ".*/in/imu.csv:5" "$CMKF" allan --imu "$work/in/imu.csv" --out "$work/out"
mk; expect_error "allan: tau off the grid" "<command line>:0" "$CMKF" allan --imu "$work/in/imu.csv" \
  --tau 0.15 --out "$work/out"
mk; expect_error "allan: tau beyond half" "<command line>:0" "$CMKF" allan --imu "$work/in/imu.csv" \
  --tau 1000 --out "$work/out"
mk; expect_error "allan: confidence 1" "<command line>:0" "$CMKF" allan --imu "$work/in/imu.csv" \
  --confidence 1 --out "$work/out"
expect_error "allan: missing file" ".*/nowhere.csv:0" "$CMKF" allan --imu "$work/nowhere.csv" --out "$work/out"
# An axis without any change (dv = 0) has an Allan deviation of exactly 0 and no interval:
# refused, not written as NaN.
awk -F, 'NR == 1 { print; next } { print $1 "," $2 ",0" }' "$work/static/imu.csv" > "$work/constant.csv"
expect_error "allan: constant axis" ".*/constant.csv:0" "$CMKF" allan --imu "$work/constant.csv" --out "$work/out"
grep -q 'axis y' "$work/stderr" && ok || bad "allan: constant axis not named: $(cat "$work/stderr")"

# --- cmkf plan ------------------------------------------------------------------------------
fixed=(--set 'filter.estimator="fixed"' --set 'filter.S_v0=[1e-6,1e-6]')
"$CMKF" plan "${fixed[@]}" --set 'filter.R_diag=[2e-8,2e-6,2e-8,2e-6]' --set duration=1200 \
  --runs 10 --out "$work/plan" > "$work/plan.out" || bad "plan"
grep -q '"format": "cmkf-plan-2"' "$work/plan/plan.json" && ok || bad "plan.json format"
grep -q '"runs": [0-9]' "$work/plan/plan.json" && ok || bad "plan.json runs"
grep -q '| \*\*family\*\* |' "$work/plan/plan.md" && ok || bad "plan.md family row"
grep -q 'REQ-NIS-01' "$work/plan.out" && ok || bad "plan table names the check that carries it"
expect_error "plan: adaptive filter" "<configuration>:0" "$CMKF" plan --out "$work/out"
# A dynamics mismatch (the bias time constant) is predicted, carried by the bias's NEES.
"$CMKF" plan "${fixed[@]}" --set 'filter.tau=[1800.0,1800.0]' --set duration=1200 --runs 10 \
  --out "$work/plan-tau" --quiet || bad "plan: tau mismatch"
grep -A1 '"carried_by"' "$work/plan-tau/plan.json" | grep -q '"REQ-NEES' && ok ||
  bad "plan: tau mismatch carried by the NEES checks"
expect_error "plan: delayed fixes" "<configuration>:0" "$CMKF" plan "${fixed[@]}" \
  --set truth.fix_delay=1 --out "$work/out"
expect_error "plan: heavy-tailed truth" "<configuration>:0" "$CMKF" plan "${fixed[@]}" \
  --set 'truth.vrw_shape="student_t4"' --out "$work/out"
expect_error "plan: --power 1" "<command line>:0" "$CMKF" plan "${fixed[@]}" --power 1 --out "$work/out"
expect_error "plan: --power nan" "<command line>:0" "$CMKF" plan "${fixed[@]}" --power nan --out "$work/out"
expect_error "plan: --alpha 0.7" "<command line>:0" "$CMKF" plan "${fixed[@]}" --alpha 0.7 --out "$work/out"
expect_error "plan: --runs 1" "<command line>:0" "$CMKF" plan "${fixed[@]}" --runs 1 --out "$work/out"
expect_error "plan: bad key" "--set\[3\]:1" "$CMKF" plan "${fixed[@]}" --set filter.bogus=1 --out "$work/out"
expect_error "plan: missing requirements" ".*/nowhere.toml:0" "$CMKF" plan "${fixed[@]}" \
  --requirements "$work/nowhere.toml" --out "$work/out"

checks_summary
