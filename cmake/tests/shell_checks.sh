# Shared by the suite's shell tests, sourced through $CMKF_SHELL_CHECKS (cmkf_shell_checks_env,
# cmake/CmkfTargets.cmake): a scratch folder removed on exit, the tally of checks, the check
# that a bad input is refused as docs/robustness.md says, and the polling helpers of the
# signal tests. A script ends with `checks_summary [LABEL]`, whose status is the test's.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fails=0
pass=0
ok() { pass=$((pass + 1)); }
bad() { echo "FAIL: $*"; fails=$((fails + 1)); }
checks_summary() {  # [label]: prints the tally; fails if any check failed
  echo "${1:+$1: }$pass passed, $fails failed"
  [ "$fails" -eq 0 ]
}

# name, expected FILE:LINE prefix regex, command...: the command exits 2 with exactly one
# stderr line `cmkf: error: FILE:LINE: ...` and leaves nothing in $work/out.
expect_error() {
  local name=$1 where=$2
  shift 2
  rm -rf "$work/out"
  "$@" > "$work/stdout" 2> "$work/stderr"
  local rc=$?
  [ $rc -eq 2 ] || { bad "$name: exit code $rc, expected 2 ($(head -c 300 "$work/stderr"))"; return; }
  [ "$(wc -l < "$work/stderr")" -eq 1 ] || { bad "$name: stderr is not one line: $(cat "$work/stderr")"; return; }
  grep -Eq "^cmkf: error: ${where}: .+" "$work/stderr" || { bad "$name: message '$(cat "$work/stderr")' does not match '$where'"; return; }
  if [ -d "$work/out" ]; then
    local left
    left=$(ls -A "$work/out")
    [ -z "$left" ] || { bad "$name: output left behind: $left"; return; }
  fi
  ok
}

# Polling instead of fixed sleeps (a loaded 2-core machine): 10 ms steps, at most 10 s.
now_ms() { echo $(( $(date +%s%N) / 1000000 )); }
wait_for() {  # PID PATH: until PATH exists (0) or PID ended (1), at most 10 s (2)
  local i
  for i in $(seq 1000); do
    [ -e "$2" ] && return 0
    kill -0 "$1" 2>/dev/null || return 1
    sleep 0.01
  done
  return 2
}
wait_end_ms() {  # PID: waits up to 10 s for it to end; prints the milliseconds it took
  local t0 i
  t0=$(now_ms)
  for i in $(seq 1000); do
    kill -0 "$1" 2>/dev/null || break
    sleep 0.01
  done
  echo $(( $(now_ms) - t0 ))
}
