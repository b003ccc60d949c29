#!/usr/bin/env bash
# Robustness corpus (corpus.tsv next to this file): every hostile input ends with exit code 2,
# exactly one stderr line `cmkf: error: LOCATION: ...`, no crash or hang, and nothing left in
# the output folder; a campaign folder given as input is left as it was (no new evidence, no
# report, no rewritten file).
#
#   bash robustness_test.sh CMKF_BINARY REPO_ROOT
#
# corpus.tsv: one case per line, `name<TAB>location-regex<TAB>prepare<TAB>command`; `prepare`
# (`-`: none) and `command` are bash snippets with the placeholders
#   {cmkf}    the binary                  {work}   a fresh scratch folder for the case
#   {out}     {work}/out, must be left absent or empty (`ls -A`)
#   {sim}     a read-only simulation folder (imu.csv, fixes.csv, truth.csv; seed 7, 60 s)
#   {in}      {work}/in, a writable copy of {sim}'s imu.csv and fixes.csv
#   {camp}    a writable copy of a small finished campaign (verified and reported)
#   {shards}  a folder with writable copies s0 s1 s2 of a 3-shard campaign (--shard k/3)
#   {models}  the repository's models/ folder
#   {model}   {work}/model.toml, a writable copy of models/gnss-10hz.toml
# Lines starting with `#` and empty lines are comments.
set -u
if [ $# -ne 2 ]; then
  echo "usage: bash $0 CMKF_BINARY REPO_ROOT" >&2
  exit 2
fi
CMKF=$(readlink -f "$1")
ROOT=$(readlink -f "$2")
HERE=$(cd "$(dirname "$0")" && pwd)
CORPUS=$HERE/corpus.tsv
MIN_CASES=260
[ -x "$CMKF" ] || { echo "FAIL: no executable $CMKF"; exit 1; }
[ -r "$CORPUS" ] || { echo "FAIL: no corpus $CORPUS"; exit 1; }

tmp=$(mktemp -d)
trap 'chmod -R u+w "$tmp" 2>/dev/null; rm -rf "$tmp"' EXIT
start=$(date +%s)

# --- fixtures, built once ------------------------------------------------------------------
fx=$tmp/fixtures
mkdir -p "$fx"
fixture() {  # label, command...: a fixture that cannot be built ends the test
  local label=$1
  shift
  "$@" > "$fx/$label.log" 2>&1
  local rc=$?
  if [ "$label" = camp ] && [ $rc -eq 1 ]; then rc=0; fi  # a finished campaign may fail its verdict
  if [ $rc -ne 0 ]; then
    echo "FAIL: fixture $label: exit code $rc: $(head -c 500 "$fx/$label.log")"
    exit 1
  fi
}
fixture sim "$CMKF" simulate --seed 7 --duration 60 --out "$fx/sim"
fixture camp "$CMKF" campaign --runs 4 --seed 3 --set duration=10.0 --set campaign.raw_runs=2 \
  --quiet --out "$fx/camp"
for k in 0 1 2; do
  fixture "s$k" "$CMKF" campaign --runs 6 --seed 3 --set duration=10.0 --set campaign.raw_runs=2 \
    --set campaign.chunk_runs=2 --shard "$k/3" --quiet --out "$fx/shards/s$k"
done
for f in "$fx/camp/evidence.json" "$fx/camp/report.html" "$fx/shards/s0/.chunks/config.json"; do
  [ -s "$f" ] || { echo "FAIL: fixture file $f missing"; exit 1; }
done
chmod -R a-w "$fx/sim"

# A folder's state: every path (hidden ones too) with its type, and every file's SHA-256.
tree_state() {
  (cd "$1" && find . -printf '%y %p\n' | LC_ALL=C sort &&
    find . -type f -print0 | LC_ALL=C sort -z | xargs -0 -r sha256sum)
}

# --- the cases -------------------------------------------------------------------------------
passed=0
failed=0
cases=0
declare -A seen=()
fail() { echo "FAIL: $1: $2"; failed=$((failed + 1)); }

run_case() {  # name, location, prepare, command
  local name=$1 where=$2 prep=$3 cmd=$4
  local work=$tmp/case
  chmod -R u+w "$work" 2>/dev/null
  rm -rf "$work"
  mkdir -p "$work"
  local line="$prep"$'\t'"$cmd"
  # Copies only for the placeholders the case uses.
  if [[ $line == *"{in}"* ]]; then
    mkdir -p "$work/in"
    cp "$fx/sim/imu.csv" "$fx/sim/fixes.csv" "$work/in/"
  fi
  if [[ $line == *"{camp}"* ]]; then cp -a "$fx/camp" "$work/camp"; fi
  if [[ $line == *"{shards}"* ]]; then cp -a "$fx/shards" "$work/shards"; fi
  if [[ $line == *"{model}"* ]]; then cp "$ROOT/models/gnss-10hz.toml" "$work/model.toml"; fi
  local s
  subst() {
    s=$1
    s=${s//\{cmkf\}/$CMKF}
    s=${s//\{work\}/$work}
    s=${s//\{out\}/$work/out}
    s=${s//\{sim\}/$fx/sim}
    s=${s//\{in\}/$work/in}
    s=${s//\{camp\}/$work/camp}
    s=${s//\{shards\}/$work/shards}
    s=${s//\{models\}/$ROOT/models}
    s=${s//\{model\}/$work/model.toml}
  }
  if [ "$prep" != "-" ]; then
    subst "$prep"
    (cd "$work" && timeout -k 5 60 bash -c "$s") > "$work/.prep.log" 2>&1 < /dev/null
    local prc=$?
    if [ $prc -ne 0 ]; then
      fail "$name" "prepare failed (exit code $prc): $(head -c 300 "$work/.prep.log")"
      return
    fi
  fi
  # The input campaign folders as prepared: a refused command must leave them as they are.
  local before_camp="" before_shards=""
  [ -d "$work/camp" ] && before_camp=$(tree_state "$work/camp")
  [ -d "$work/shards" ] && before_shards=$(tree_state "$work/shards")
  subst "$cmd"
  (cd "$work" && timeout -k 5 60 bash -c "$s") > "$tmp/stdout" 2> "$tmp/stderr" < /dev/null
  local rc=$?
  local err
  err=$(head -c 600 "$tmp/stderr" | tr '\n' '|')
  if [ $rc -eq 124 ] || [ $rc -eq 137 ]; then
    fail "$name" "hang: no exit within 60 s (exit code $rc)"
    return
  fi
  if [ $rc -ne 2 ]; then
    local why="exit code $rc, expected 2"
    [ $rc -gt 128 ] && why="crash: signal $((rc - 128)) (exit code $rc)"
    fail "$name" "$why; stderr: $err"
    return
  fi
  local nl
  nl=$(wc -l < "$tmp/stderr")
  if [ "$nl" -ne 1 ] || [ -n "$(tail -c 1 "$tmp/stderr")" ]; then
    fail "$name" "stderr is not exactly one line ($nl line breaks): $err"
    return
  fi
  if ! grep -Eq -- "^cmkf: error: ${where}: .+" "$tmp/stderr"; then
    fail "$name" "message '$(cat "$tmp/stderr")' does not match '$where'"
    return
  fi
  if [ -e "$work/out" ] || [ -L "$work/out" ]; then
    if [ ! -d "$work/out" ]; then
      fail "$name" "output left behind: $work/out is a $(stat -c %F "$work/out")"
      return
    fi
    local left
    left=$(ls -A "$work/out" | tr '\n' ' ')
    if [ -n "$left" ]; then
      fail "$name" "output left behind in {out}: $left"
      return
    fi
  fi
  if [ -n "$before_camp" ] && [ "$(tree_state "$work/camp")" != "$before_camp" ]; then
    fail "$name" "the input campaign {camp} was changed: $(diff <(echo "$before_camp") \
      <(tree_state "$work/camp") | grep '^[<>]' | head -5 | tr '\n' ' ')"
    return
  fi
  if [ -n "$before_shards" ] && [ "$(tree_state "$work/shards")" != "$before_shards" ]; then
    fail "$name" "the input shards {shards} were changed: $(diff <(echo "$before_shards") \
      <(tree_state "$work/shards") | grep '^[<>]' | head -5 | tr '\n' ' ')"
    return
  fi
  passed=$((passed + 1))
}

lineno=0
while IFS= read -r row || [ -n "$row" ]; do
  lineno=$((lineno + 1))
  case "$row" in '' | '#'*) continue ;; esac
  IFS=$'\t' read -r name where prep cmd extra <<< "$row"
  if [ -z "${cmd:-}" ] || [ -n "${extra:-}" ]; then
    fail "corpus.tsv:$lineno" "not 4 tab-separated columns: $row"
    continue
  fi
  if [ -n "${seen[$name]:-}" ]; then
    fail "corpus.tsv:$lineno" "case name '$name' repeats line ${seen[$name]}"
    continue
  fi
  seen[$name]=$lineno
  cases=$((cases + 1))
  run_case "$name" "$where" "$prep" "$cmd"
done < "$CORPUS"

echo "$cases cases in $(( $(date +%s) - start )) s"
too_few=0
if [ "$cases" -lt "$MIN_CASES" ]; then
  echo "FAIL: only $cases cases ran, at least $MIN_CASES are required"
  too_few=1
fi
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ] && [ "$too_few" -eq 0 ]
