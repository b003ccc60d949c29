#!/usr/bin/env bash
# ctest cli.junit: `--junit FILE` of `cmkf campaign` and `cmkf verify`. A failing campaign, a
# passing verify and a paired campaign write JUnit files that are valid against
# docs/schemas/junit.xsd (xmllint) and that a standard parser (python's xml.etree) reads with
# as many test cases as evidence.json has checks, as many failures as rejected checks and as
# many skips as checks not applicable; the exit code is the verdict's, as without --junit.
# A folder, an unwritable path, a path in a folder that does not exist, a path inside the
# campaign and the option given twice are each one located line, exit 2, and leave nothing.
set -euo pipefail
cmkf=$1 root=$2 work=$3
rm -rf "$work"; mkdir -p "$work/logs"
log="$work/logs"
fail() { echo "FAIL: $*"; exit 1; }
xsd="$root/docs/schemas/junit.xsd"
command -v xmllint > /dev/null || fail "xmllint not found (libxml2-utils, ci/install-deps)"

# A model the suite ships no code for, short and small: the correct filter passes, R doubled
# fails its NIS checks.
tracker="$root/examples/user-filter/tracking.toml"
small=(--quiet --threads 2 --scenario "$tracker" --seed 5 --runs 40 --set duration=2400.0
       --set campaign.raw_runs=1)
wrong_r='filter.R=[[2.0, 0.0], [0.0, 2.0]]'

expect() {  # expect NAME EXPECTED_EXIT COMMAND...
  local name=$1 want=$2; shift 2
  set +e
  "$@" > "$log/$name.log" 2>&1
  local rc=$?
  set -e
  [ "$rc" -eq "$want" ] || { cat "$log/$name.log"; fail "$name: exit $rc, expected $want"; }
}

# check_junit XML [LABEL=]EVIDENCE...: the file is valid against the schema, and its suites,
# test cases, failures and skips are evidence.json's, per suite and in total. With LABEL= the
# suites of that evidence are named LABEL/REQUIREMENT.
check_junit() {
  local xml=$1; shift
  xmllint --noout --schema "$xsd" "$xml" 2> "$xml.xmllint" || { cat "$xml.xmllint"; fail "$xml: not valid"; }
  python3 - "$xml" "$@" <<'PY'
import json, sys, xml.etree.ElementTree as ET
xml, sources = sys.argv[1], sys.argv[2:]
root = ET.parse(xml).getroot()
assert root.tag == "testsuites", root.tag
suites = {s.get("name"): s for s in root.findall("testsuite")}
want_suites, total = [], {"tests": 0, "failures": 0, "skipped": 0}
for src in sources:
    label, _, path = src.rpartition("=")
    ev = json.load(open(path))
    ids = [r["id"] for r in ev["requirements"]]
    ids += [i for i in dict.fromkeys(t["requirement"] for t in ev["tests"]) if i not in ids]
    for rid in ids:
        name = f"{label}/{rid}" if label else rid
        want_suites.append(name)
        tests = [t for t in ev["tests"] if t["requirement"] == rid]
        want = {"tests": len(tests),
                "failures": sum(t["applicable"] and not t["passed"] for t in tests),
                "skipped": sum(not t["applicable"] for t in tests)}
        s = suites.get(name)
        assert s is not None, f"{xml}: no suite {name}"
        cases = s.findall("testcase")
        got = {"tests": len(cases),
               "failures": sum(c.find("failure") is not None for c in cases),
               "skipped": sum(c.find("skipped") is not None for c in cases)}
        attrs = {k: int(s.get(k)) for k in want}
        assert got == want == attrs, f"{xml}: suite {name}: cases {got}, attributes {attrs}, evidence {want}"
        assert [c.get("name") for c in cases] == [t["id"] for t in tests], f"{name}: names"
        assert all(c.get("classname") == name for c in cases), f"{name}: classname"
        for c, t in zip(cases, tests):
            f = c.find("failure")
            if f is not None:
                m = f.get("message")
                assert f"Holm-adjusted p = {t['p_adjusted']:.3g}" in m, m
                assert f"statistic {t['statistic']:.6g}" in m, m
        for k in total:
            total[k] += want[k]
assert [s.get("name") for s in root.findall("testsuite")] == want_suites, "suite order"
assert int(root.get("tests")) == total["tests"], "root tests"
assert int(root.get("failures")) == total["failures"], "root failures"
assert sum(1 for _ in root.iter("testcase")) == total["tests"], "test cases outside the suites"
print(f"{xml.rsplit('/', 1)[-1]}: {len(want_suites)} suites, {total['tests']} test cases, "
      f"{total['failures']} failures, {total['skipped']} skipped, as in the evidence")
PY
}

# 1. A failing campaign: exit 1 with and without --junit, failures in the file.
expect fail-camp 1 "$cmkf" campaign "${small[@]}" --set "$wrong_r" --no-report \
  --out "$work/fail" --junit "$work/fail.xml"
grep -q "^junit: " "$log/fail-camp.log" && fail "a quiet campaign printed the JUnit line"
check_junit "$work/fail.xml" "$work/fail/evidence.json"
python3 -c "import sys, xml.etree.ElementTree as ET; sys.exit(0 if int(ET.parse(sys.argv[1]).getroot().get('failures')) > 0 else 1)" \
  "$work/fail.xml" || fail "the failing campaign's JUnit file has no failure"
expect fail-verify 1 "$cmkf" verify "$work/fail" --junit "$work/fail-verify.xml"
grep -q "^junit: $work/fail-verify.xml$" "$log/fail-verify.log" || fail "verify: no junit line"
cmp -s "$work/fail.xml" "$work/fail-verify.xml" || fail "verify wrote other bytes than the campaign"
expect fail-verify-plain 1 "$cmkf" verify --quiet "$work/fail"

# 2. A passing verify: exit 0, no failure, the same counts.
expect pass-camp 0 "$cmkf" campaign "${small[@]}" --no-verify --out "$work/pass"
expect pass-verify 0 "$cmkf" verify --quiet "$work/pass" --junit "$work/pass.xml"
check_junit "$work/pass.xml" "$work/pass/evidence.json"
grep -q "<failure" "$work/pass.xml" && fail "a passing verdict has a failure"

# 3. A paired campaign: one file, a suite per estimator and requirement.
expect paired 1 "$cmkf" campaign "${small[@]}" --set 'filter.estimator=["fixed","ml"]' \
  --set "$wrong_r" --no-report --out "$work/paired" --junit "$work/paired.xml"
check_junit "$work/paired.xml" "fixed=$work/paired/fixed/evidence.json" \
  "ml=$work/paired/ml/evidence.json"

# 4. Bad input: one line `cmkf: error: PATH:0: ...`, exit 2, nothing left.
refused() {  # refused NAME LOCATION COMMAND...
  local name=$1 where=$2; shift 2
  expect "$name" 2 "$@"
  [ "$(wc -l < "$log/$name.log")" -eq 1 ] || { cat "$log/$name.log"; fail "$name: not one line"; }
  grep -qF "cmkf: error: $where:0: " "$log/$name.log" || { cat "$log/$name.log"; fail "$name: not located at $where"; }
}
mkdir "$work/folder"
snapshot() { (cd "$work" && find . -path ./logs -prune -o -print | LC_ALL=C sort); }
before=$(snapshot)
for verb in campaign verify; do
  if [ "$verb" = campaign ]; then
    args=(campaign "${small[@]}" --out "$work/bad"); bad_out="$work/bad"
  else
    args=(verify "$work/pass"); bad_out=""
    mv "$work/pass/evidence.json" "$work/evidence.json.kept"
  fi
  refused "$verb-folder" "$work/folder" "$cmkf" "${args[@]}" --junit "$work/folder"
  refused "$verb-proc" /proc/cmkf-junit.xml "$cmkf" "${args[@]}" --junit /proc/cmkf-junit.xml
  refused "$verb-nodir" "$work/none/j.xml" "$cmkf" "${args[@]}" --junit "$work/none/j.xml"
  refused "$verb-twice" "<command line>" "$cmkf" "${args[@]}" --junit "$work/a.xml" \
    --junit "$work/b.xml"
  if [ "$verb" = campaign ]; then
    refused "$verb-inside" "$work/bad/j.xml" "$cmkf" "${args[@]}" --junit "$work/bad/j.xml"
    refused "$verb-no-verify" "<command line>" "$cmkf" "${args[@]}" --no-verify --junit "$work/a.xml"
    [ ! -e "$bad_out" ] || fail "a refused campaign left $bad_out"
  else
    refused "$verb-inside" "$work/pass/j.xml" "$cmkf" "${args[@]}" --junit "$work/pass/j.xml"
    [ ! -e "$work/pass/evidence.json" ] || fail "a refused verify wrote evidence.json"
    mv "$work/evidence.json.kept" "$work/pass/evidence.json"
  fi
  after=$(snapshot)
  [ "$before" = "$after" ] || { diff <(echo "$before") <(echo "$after"); fail "$verb: left files"; }
done
[ ! -e /proc/cmkf-junit.xml ] || fail "left /proc/cmkf-junit.xml"
echo "bad --junit: exit 2, one located line, nothing left"
echo "cli.junit: ok"
