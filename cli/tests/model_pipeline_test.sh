#!/usr/bin/env bash
# ctest models.pipeline: every shipped model runs campaign -> verify -> report through the
# `cmkf` program; the refused ones exit 2 with one located line. Then, on a model the suite
# ships no code for (the example's planar tracker), the correct "ml" filter passes with a
# spread near the Cramer-Rao bound that `cmkf verify` computes, and the filter with R doubled
# fails.
set -euo pipefail
cmkf=$1 root=$2 work=$3
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

run() {  # run NAME EXPECTED_EXIT ARGS...
  local name=$1 want=$2; shift 2
  set +e
  "$cmkf" campaign --quiet --threads 2 --out "$work/$name" "$@" > "$work/$name.log" 2>&1
  local rc=$?
  set -e
  [ "$rc" -eq "$want" ] || { cat "$work/$name.log"; fail "$name: exit $rc, expected $want"; }
  echo "$name: exit $rc"
}
complete() {  # the outputs a finished campaign leaves
  for f in campaign.json ensemble.csv runs.csv blocks.csv evidence.json report.html manifest.sha256; do
    [ -s "$work/$1/$f" ] || fail "$1: missing $f"
  done
}

# Shipped models: the verdict depends on the model and estimator (0 or 1), the outputs do not.
for m in seed-planar accel-3axis-gravity gnss-10hz detectable-unobserved-mode; do
  set +e
  "$cmkf" campaign --quiet --threads 2 --runs 12 --scenario "$root/models/$m.toml" \
    --set campaign.raw_runs=2 --out "$work/$m" > "$work/$m.log" 2>&1
  rc=$?
  set -e
  [ "$rc" -le 1 ] || { cat "$work/$m.log"; fail "$m: exit $rc"; }
  complete "$m"
  grep -q '"verdict"' "$work/$m/evidence.json" || fail "$m: no verdict"
  echo "$m: verdict exit $rc"
done

# Refused models: one located line, exit 2, nothing that looks complete.
set +e
"$cmkf" campaign --quiet --scenario "$root/models/unidentifiable-full-q.toml" --out "$work/unid" \
  > "$work/unid.log" 2>&1
rc=$?
set -e
[ "$rc" -eq 2 ] || { cat "$work/unid.log"; fail "unidentifiable: exit $rc, expected 2"; }
[ "$(wc -l < "$work/unid.log")" -eq 1 ] || { cat "$work/unid.log"; fail "unidentifiable: not one line"; }
grep -q "^cmkf: error: .*unidentifiable-full-q.toml:[0-9]*:.*rank" "$work/unid.log" || { cat "$work/unid.log"; fail "unidentifiable: message"; }
[ ! -e "$work/unid/campaign.json" ] || fail "unidentifiable: left campaign.json"
set +e
"$cmkf" campaign --quiet --scenario "$root/models/detectable-unobserved-mode.toml" \
  --set 'filter.estimator="cm"' --out "$work/det-cm" > "$work/det-cm.log" 2>&1
rc=$?
set -e
[ "$rc" -eq 2 ] || { cat "$work/det-cm.log"; fail "detectable with cm: exit $rc, expected 2"; }
echo "refused models: exit 2, located"

# A model the suite has never seen: correct ml passes near the CRB; R doubled fails.
tracker="$root/examples/user-filter/tracking.toml"
run tracker-ml 0 --scenario "$tracker" --runs 100 --seed 5
complete tracker-ml
python3 - "$work/tracker-ml/evidence.json" <<'PY'
import json, sys
e = json.load(open(sys.argv[1]))["estimates"]
ratio = e["theta_final_std"][0] / e["theta_crb_std"][0]
print(f"tracker ml: sd / CRB sd = {ratio:.3f} (100 runs)")
# 100 runs: the sd of a sample sd is about 7 %; 0.8 .. 1.25 is about 3 of those.
sys.exit(0 if 0.8 <= ratio <= 1.25 else 1)
PY
run tracker-r2 1 --scenario "$tracker" --runs 100 --seed 5 --set 'filter.R=[[2.0, 0.0], [0.0, 2.0]]'
echo "models.pipeline: ok"
