#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `waymark-cli demo --quick` (1280 x 1024, fewer views, poses and support points) into a temporary
# store: every step's verdict line on stdout (usable or good), progress to 100 % on stderr, the
# true TCP error at pick and place, and the store holding what the steps saved (`db info`): the
# stereo and hand-eye calibrations, the two maps, the pick and the place job with their steps.
#   demo_quick.sh WAYMARK_CLI VERSION
set -u
cli="$1"
version="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2" >&2; fail=1; fi; }

"$cli" demo --quick --db "$tmp/w.db" >"$tmp/out" 2>"$tmp/err"
status=$?
cat "$tmp/out"
tail -n 5 "$tmp/err"
check '[[ $status -eq 0 ]]' "demo exited $status, expected 0: $(tail -n 20 "$tmp/err")"
check 'grep -q "^Waymark $version (headless demo)" "$tmp/out"' "the header lacks the version"
check 'grep -q "^  Markers (4):" "$tmp/out"' "the workstation summary lacks its four markers"
check 'grep -q "cameras (1280 x 1024)" "$tmp/out"' "the resolution asked for is not the one used"
ok='\(GOOD\|USABLE\)'
check 'grep -q "^Step 1 of 5, stereo calibration: $ok$" "$tmp/out"' "no usable stereo verdict"
check 'grep -q "^Step 2 of 5, hand-eye calibration: $ok$" "$tmp/out"' "no usable hand-eye verdict"
check 'grep -q "^Step 3 of 5, M2M map of the pick station: $ok$" "$tmp/out"' \
  "no usable M2M map verdict"
check 'grep -q "^Step 4 of 5, M2O map of the place station: $ok$" "$tmp/out"' \
  "no usable M2O map verdict"
check 'grep -q "^Step 5 of 5, pick/place: $ok$" "$tmp/out"' "no usable pick/place verdict"
check 'grep -q "saved as stereo calibration 1 of rig demo-rig (active)" "$tmp/out"' \
  "the stereo calibration is not reported saved"
check 'grep -q "saved as hand-eye calibration 1 of robot demo-ur10" "$tmp/out"' \
  "the hand-eye calibration is not reported saved"
check 'grep -q "reference (simulator truth): true error of X \[mm\] [0-9.]*" "$tmp/out"' \
  "the hand-eye's true error is not reported"
check 'grep -q "^True TCP error (simulator ground truth, never seen by the job):" "$tmp/out"' "no TCP error section"
check 'grep -q "\[100%\] done" "$tmp/err"' "progress does not reach 100 %"
check '! grep -q "^Step" "$tmp/err"' "verdicts went to stderr"

"$cli" db info --db "$tmp/w.db" >"$tmp/info" 2>&1
check 'grep -q "calibrations: *1 stereo, 1 hand-eye" "$tmp/info"' \
  "the store lacks the calibrations: $(cat "$tmp/info")"
check 'grep -q "^maps: *2 " "$tmp/info"' "the store does not hold the two maps: $(cat "$tmp/info")"
check 'grep -q "^jobs: *2 ([1-9][0-9]* steps)" "$tmp/info"' \
  "the store does not hold the pick and the place job with their steps: $(cat "$tmp/info")"
check 'grep -q "saved as M2M map [0-9]* of workstation .pick station." "$tmp/out"' \
  "the M2M map is not reported saved"
check 'grep -q "saved as pick job [0-9]*, place job [0-9]* with [0-9]* logged steps" "$tmp/out"' \
  "the jobs are not reported saved"
check 'grep -q "^  at pick: [0-9.]* mm, [0-9.]* deg" "$tmp/out"' "no true TCP error at pick"
check 'grep -q "^  at place: [0-9.]* mm, [0-9.]* deg" "$tmp/out"' "no true TCP error at place"
exit $fail
