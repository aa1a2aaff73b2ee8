#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `waymark-cli demo --quick` at a tiny resolution into a temporary store: every step's verdict
# line on stdout, progress to 100 % on stderr, the true TCP error section, and the store holding
# what the steps saved (`db info`): the stereo and hand-eye calibrations, the map and the job when
# those steps are in this build (a step not in this build must say so, never pretend).
#   demo_quick.sh WAYMARK_CLI VERSION
set -u
cli="$1"
version="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2" >&2; fail=1; fi; }

"$cli" demo --quick --resolution 640x512 --db "$tmp/w.db" >"$tmp/out" 2>"$tmp/err"
status=$?
cat "$tmp/out"
tail -n 5 "$tmp/err"
check '[[ $status -eq 0 ]]' "demo exited $status, expected 0: $(tail -n 20 "$tmp/err")"
check 'grep -q "^Waymark $version (headless demo)" "$tmp/out"' "the header lacks the version"
check 'grep -q "^Markers (4)" "$tmp/out"' "the workstation summary lacks its four markers"
check 'grep -q "cameras (640 x 512)" "$tmp/out"' "the resolution asked for is not the one used"
check 'grep -q "^Step 1 of 4, stereo calibration: \(GOOD\|USABLE\)$" "$tmp/out"' \
  "no usable stereo calibration verdict"
check 'grep -q "^Step 2 of 4, hand-eye calibration: \(GOOD\|USABLE\)$" "$tmp/out"' \
  "no usable hand-eye verdict"
check 'grep -q "^Step 3 of 4, map creation: \(GOOD\|USABLE\|NOT IN THIS BUILD\)$" "$tmp/out"' \
  "no map verdict (or 'not in this build')"
check 'grep -q "^Step 4 of 4, pick/place: \(GOOD\|USABLE\|NOT IN THIS BUILD\|SKIPPED\)$" "$tmp/out"' \
  "no pick/place verdict (or 'not in this build')"
check 'grep -q "saved as stereo calibration 1 of rig demo-rig (active)" "$tmp/out"' \
  "the stereo calibration is not reported saved"
check 'grep -q "saved as hand-eye calibration 1 of robot demo-ur10" "$tmp/out"' \
  "the hand-eye calibration is not reported saved"
check 'grep -q "reference (simulator truth): true error of X \[mm\] [0-9.]*" "$tmp/out"' \
  "the hand-eye's true error is not reported"
check 'grep -q "^True TCP error (simulator ground truth):" "$tmp/out"' "no TCP error section"
check 'grep -q "\[100%\] done" "$tmp/err"' "progress does not reach 100 %"
check '! grep -q "^Step" "$tmp/err"' "verdicts went to stderr"

"$cli" db info --db "$tmp/w.db" >"$tmp/info" 2>&1
check 'grep -q "calibrations: *1 stereo, 1 hand-eye" "$tmp/info"' \
  "the store lacks the calibrations: $(cat "$tmp/info")"
if grep -q "^Step 3 of 4, map creation: \(GOOD\|USABLE\)$" "$tmp/out"; then
  check 'grep -q "^maps: *1 " "$tmp/info"' "the map step ran but the store holds no map"
fi
if grep -q "^Step 4 of 4, pick/place: \(GOOD\|USABLE\)$" "$tmp/out"; then
  check 'grep -q "^jobs: *[1-9]" "$tmp/info"' "the job ran but the store holds no job"
  check 'grep -q "at pick" "$tmp/out" && grep -q "at place" "$tmp/out"' \
    "the TCP error at pick and place is not printed"
else
  check 'grep -q "NOT IN THIS BUILD\|SKIPPED" "$tmp/out"' "a step is missing without saying so"
  check 'grep -q "none: the pick/place" "$tmp/out"' "the missing TCP error is not explained"
fi
exit $fail
