#!/usr/bin/env bash
# `cmkf report` of a long recording reads history.csv and innovations.csv as they stream by
# (reports/src/recording_inputs.hpp): its peak memory does not grow with the files, so a
# history of gigabytes that `estimate` wrote and `verify` accepted is reported (it was refused
# beyond 1 GiB, after holding the whole text and its table).
#
# A 300 000-fix recording (history.csv about 110 MB, innovations.csv about 85 MB) against a
# 6 000-fix one: the report's peak resident memory (GNU time, %M) may grow by less than a
# quarter of the two files' size. Holding either file's text alone grows it by more. (What
# still grows is verify's recomputed verdict, about 50 bytes a fix.) The IMU file is moved
# away, so that the Allan deviation, which reads it whole, is not part of the measurement.
set -u
CMKF=$1
# shellcheck source=../../cmake/tests/shell_checks.sh
source "${CMKF_SHELL_CHECKS:?run by ctest (cmkf_shell_checks_env)}"
TIME=/usr/bin/time
[ -x "$TIME" ] || { echo "SKIP: no GNU time at $TIME"; exit 0; }
# AddressSanitizer keeps freed memory in quarantine: off, so that what is measured is what is
# held (ci/sanitize runs this test too).
export ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}quarantine_size_mb=0

peak_kb() {  # duration label: simulate, estimate, verify, then the report's peak RSS in KB
  local d="$work/$2"
  "$CMKF" simulate --seed 4 --duration "$1" --out "$d/rec" > /dev/null || { bad "simulate $1 s"; return; }
  "$CMKF" estimate --imu "$d/rec/imu.csv" --fixes "$d/rec/fixes.csv" --out "$d/est" --quiet \
    || { bad "estimate $1 s"; return; }
  "$CMKF" verify "$d/est" --quiet
  [ $? -le 1 ] || { bad "verify $1 s"; return; }
  mv "$d/rec/imu.csv" "$d/rec/imu.away"
  "$TIME" -f '%M' -o "$d/peak" "$CMKF" report "$d/est" --quiet 2> "$d/err" \
    || { bad "report $1 s: $(cat "$d/err")"; return; }
  (cd "$d/est" && sha256sum --quiet -c manifest.sha256) || bad "report $1 s: manifest"
  tail -1 "$d/peak"
}
small=$(peak_kb 600 short)
large=$(peak_kb 30000 long)
files_kb=$(( ($(stat -c %s "$work/long/est/history.csv") + $(stat -c %s "$work/long/est/innovations.csv")) / 1024 ))
echo "report peak: ${small:-?} KB (6 000 fixes), ${large:-?} KB (300 000 fixes; history.csv and innovations.csv: $files_kb KB)"
if [ -n "$small" ] && [ -n "$large" ]; then
  [ $((large - small)) -lt $((files_kb / 4)) ] \
    || bad "the report's peak memory grew by $((large - small)) KB for $files_kb KB of data"
  grep -q 'rows are drawn through' "$work/long/est/report.md" \
    || bad "the long record's figures do not say they are reduced"
  grep -q 'rows are drawn through' "$work/short/est/report.md" \
    && bad "the short record's figures say they are reduced"
fi
[ "$fails" -eq 0 ] && echo "passed"
[ "$fails" -eq 0 ]
