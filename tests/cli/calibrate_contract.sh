#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Contract of `waymark-cli sim capture` + `waymark-cli calibrate mono|stereo|handeye` at
# 640 x 512: simulated capture directories go through the calibration and the written files are
# compared with the ground truth beside the images; bad input exits 2 with a message naming the
# file and field.
#   calibrate_contract.sh CLI CHECKER DATA_DIR PLATES_DIR
set -u
cli="$1"
checker="$2"
data="$3"
plates="$4"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2" >&2; fail=1; fi; }
run() {  # run a command that must succeed, showing its output on failure
  if ! "$@" >"$tmp/last.out" 2>"$tmp/last.err"; then
    echo "FAIL: $* exited $?" >&2; cat "$tmp/last.out" "$tmp/last.err" >&2; fail=1; return 1
  fi
}

# 1. Stereo capture of the circle-mark plate, calibrate stereo, compare with the truth.
run "$cli" sim capture --scenario "$data/capture_circle.json" --out "$tmp/stereo" --kind stereo \
  --views 10 --width 640 --height 512
for f in capture.json plate.json ground_truth.json scenario.json view_000_left.png view_009_right.png; do
  check '[[ -s "$tmp/stereo/$f" ]]' "sim capture did not write $f"
done
check 'grep -q "\"format\": \"waymark-capture\"" "$tmp/stereo/capture.json"' "manifest lacks its format"
run "$cli" calibrate stereo --images "$tmp/stereo" --plate "$tmp/stereo/plate.json" \
  --out "$tmp/calib.json" --opencv-yaml "$tmp/stereo.yaml" --ros-dir "$tmp/ros"
cat "$tmp/last.out"
check 'grep -q "Rectification error (Eq. 39)" "$tmp/last.out"' "stereo report lacks the rectification error"
check 'grep -q "Verdict: " "$tmp/last.out"' "stereo report lacks a verdict"
check 'grep -q "| view | left points | left RMS" "$tmp/last.out"' "stereo report lacks the per-view table"
check 'grep -q "detecting the plate in view" "$tmp/last.err"' "no progress on stderr"
check 'grep -q "\[100%\] done" "$tmp/last.err"' "progress on stderr does not reach 100 %"
check 'grep -q "Reprojection RMS: each camera alone left [0-9.]* px, right [0-9.]* px; stereo" "$tmp/last.out"' \
  "stereo report lacks each camera's own RMS beside the stereo RMS"
check '! grep -q "| ok |" <(grep -E "^\| [0-9]+ \| 0 \|" "$tmp/last.out")' "a view without left points says ok"
check 'grep -q "\"rms_px\"" "$tmp/calib.json" && grep -q "\"rms_left_px\"" "$tmp/calib.json"' \
  "calib.json lacks the RMS"
check 'grep -q "\"verdict\"" "$tmp/calib.json" && grep -q "\"rule\": \"stereo.rectification_px\"" "$tmp/calib.json"' \
  "calib.json lacks the verdict"
for key in "E:" "F:" "Q:" "R1:" "P2:"; do
  check 'grep -q "^$key" "$tmp/stereo.yaml"' "stereo.yaml lacks $key"
done
for f in calib.json stereo.yaml ros/left.yaml ros/right.yaml; do
  check '[[ -s "$tmp/$f" ]]' "calibrate stereo did not write $f"
done
# Bounds at 640 x 512 (fx = 625 px), 10 views: the stereo file carries no per-parameter sigma,
# so these are about five times what this seed gives (fx 0.02 %, cx/cy 0.23 px, right_from_left
# 0.11 mm / 0.01 deg): focal length 0.2 %, principal point 1.5 px, 0.5 mm / 0.05 deg. The
# full-size accuracy targets belong to the stereo-accuracy experiment.
"$checker" stereo "$tmp/calib.json" "$tmp/stereo/ground_truth.json" 0.002 1.5 0.5 0.05 || {
  echo "FAIL: stereo calibration is not close to the ground truth" >&2; fail=1; }

# 1b. Saving into the store: --db PATH --activate, then `db info` shows the history.
run "$cli" calibrate stereo --images "$tmp/stereo" --plate "$tmp/stereo/plate.json" \
  --out "$tmp/calib_db.json" --db "$tmp/w.db" --activate
check 'grep -q "saved into the store as stereo calibration 1 of rig \"waymark-cli sim capture.*\", now the rig.s active calibration" "$tmp/last.out"' \
  "calibrate stereo --db did not say it saved into the store"
run "$cli" calibrate stereo --images "$tmp/stereo" --plate "$tmp/stereo/plate.json" \
  --out "$tmp/calib_db2.json" --db "$tmp/w.db"
run "$cli" db --db "$tmp/w.db" info
cat "$tmp/last.out"
check 'grep -q "calibrations:    2 stereo" "$tmp/last.out"' "db info does not count the two stereo calibrations"
check 'grep -q "^  rig waymark-cli sim capture.*:$" "$tmp/last.out"' "db info lacks the rig of the history"
check 'grep -A1 "^  rig " "$tmp/last.out" | grep -q "stereo 2 .*RMS [0-9.]* px, rectification"' \
  "db info does not list the newest calibration first with its RMS"
check 'grep -q "stereo 1 .*\[active\]" "$tmp/last.out"' "db info does not mark the activated calibration"
run "$cli" db --db "$tmp/w.db" info --json
check 'grep -q "\"calibration_history\"" "$tmp/last.out" && grep -q "\"epipolar_rms_px\"" "$tmp/last.out"' \
  "db info --json lacks the calibration history"
run "$cli" db --db "$tmp/w.db" check
check 'grep -q "^ok" "$tmp/last.out"' "the store with calibrations and images does not pass db check"

# 1c. A pair taken at two moments (view 4's right image is view 7's): left out, said so.
cp -r "$tmp/stereo" "$tmp/desync"
cp "$tmp/stereo/view_007_right.png" "$tmp/desync/view_004_right.png"
run "$cli" calibrate stereo --images "$tmp/desync" --plate "$tmp/desync/plate.json" --out "$tmp/desync.json"
check 'grep -q "| 4 |.*left out: the two cameras do not agree on this view (not taken at the same moment?)" "$tmp/last.out"' \
  "the desynchronised pair is not reported as left out"
check 'grep -q "Left out (the cameras disagree on these pairs): views 4$" "$tmp/last.out"' \
  "the report does not list the left-out pair"

# 1d. Left and right swapped in the manifest: a warning in the verdict.
cp -r "$tmp/stereo" "$tmp/swapped"
sed -i -e 's/"left":/"tmp_side":/' -e 's/"right":/"left":/' -e 's/"tmp_side":/"right":/' "$tmp/swapped/capture.json"
run "$cli" calibrate stereo --images "$tmp/swapped" --plate "$tmp/swapped/plate.json" --out "$tmp/swapped.json"
check 'grep -q "left and right are probably swapped" "$tmp/last.out"' "swapped cameras are accepted silently"

# 2. Mono calibration of each camera: within 4 sigma of the solver's own uncertainty.
for cam in left right; do
  run "$cli" calibrate mono --images "$tmp/stereo" --plate "$tmp/stereo/plate.json" --camera $cam \
    --out "$tmp/mono_$cam.json" --opencv-yaml "$tmp/mono_$cam.yaml"
  "$checker" mono "$tmp/mono_$cam.json" "$tmp/stereo/ground_truth.json" $cam 4 || {
    echo "FAIL: mono $cam is not within 4 sigma of the truth" >&2; fail=1; }
done

# 3. Hand-eye capture (perfect robot in this scenario) with the stereo calibration from step 1.
run "$cli" sim capture --scenario "$data/capture_circle.json" --out "$tmp/handeye" --kind handeye \
  --views 6 --width 640 --height 512
check 'grep -q "\"rotvec_rad\"" "$tmp/handeye/capture.json"' "hand-eye manifest lacks robot poses"
run "$cli" calibrate handeye --images "$tmp/handeye" --plate "$tmp/handeye/plate.json" \
  --stereo "$tmp/calib.json" --out "$tmp/handeye.json"
cat "$tmp/last.out"
check 'grep -q "Chain error (Eq. 87)" "$tmp/last.out"' "hand-eye report lacks the chain error"
# Perfect robot: X inherits the stereo calibration's error (step 1: 0.1 mm, 0.01 deg) and the
# plate detection noise over 6 poses; this seed gives 0.09 mm / 0.02 deg. Bound 0.5 mm / 0.15 deg.
"$checker" handeye "$tmp/handeye.json" "$tmp/handeye/ground_truth.json" 0.5 0.15 || {
  echo "FAIL: hand-eye is not close to the ground truth" >&2; fail=1; }

# 4. ChArUco board, partly visible views allowed: mono calibration of the left camera.
run "$cli" sim capture --scenario "$data/capture_charuco.json" --out "$tmp/charuco" --kind stereo \
  --views 8 --width 640 --height 512
run "$cli" calibrate mono --images "$tmp/charuco" --plate "$plates/charuco_5x7.json" --camera left \
  --out "$tmp/mono_charuco.json"
"$checker" mono "$tmp/mono_charuco.json" "$tmp/charuco/ground_truth.json" left 4 || {
  echo "FAIL: ChArUco mono is not within 4 sigma of the truth" >&2; fail=1; }

# 5. Bad input: exit 2 and a message naming the file / field.
expect_bad() {
  local pattern="$1"; shift
  local err
  err=$("$cli" "$@" 2>&1 >/dev/null)
  local got=$?
  if [[ $got -ne 2 ]]; then echo "FAIL: waymark-cli $* exited $got, expected 2" >&2; fail=1; fi
  if ! grep -q -- "$pattern" <<<"$err"; then
    echo "FAIL: waymark-cli $* did not say '$pattern': $err" >&2; fail=1
  fi
}
plate="$plates/halcon_7x7.json"
expect_bad "$tmp/missing: not a directory" calibrate stereo --images "$tmp/missing" --plate "$plate" --out "$tmp/x.json"
mkdir -p "$tmp/empty"
expect_bad "$tmp/empty/capture.json: missing" calibrate stereo --images "$tmp/empty" --plate "$plate" --out "$tmp/x.json"
sed 's/"pitch_mm": 12.5/"pitch_mm": -1/' "$plate" >"$tmp/bad_plate.json"
expect_bad "bad_plate.json: pitch_mm" calibrate stereo --images "$tmp/stereo" --plate "$tmp/bad_plate.json" --out "$tmp/x.json"
sed 's/"square_mm": 20.0/"square_mm": "big"/' "$plates/chessboard_9x6.json" >"$tmp/bad_chess.json"
expect_bad "bad_chess.json: square_mm: expected a number" calibrate mono --camera left --images "$tmp/stereo" --plate "$tmp/bad_chess.json" --out "$tmp/x.json"
# A view whose right image has another size.
cp -r "$tmp/stereo" "$tmp/mixed"
"$cli" sim capture --scenario "$data/capture_circle.json" --out "$tmp/small" --kind stereo --views 3 \
  --width 320 --height 256 >/dev/null 2>&1
cp "$tmp/small/view_001_right.png" "$tmp/mixed/view_003_right.png"
expect_bad "view_003_right.png: image is 320 x 256, but .*view_000_left.png is 640 x 512" \
  calibrate stereo --images "$tmp/mixed" --plate "$plate" --out "$tmp/x.json"
# ... found before anything is detected, and without a source location for the person.
"$cli" calibrate stereo --images "$tmp/mixed" --plate "$plate" --out "$tmp/x.json" 2>"$tmp/mixed.err" >/dev/null
check '! grep -q "detecting the plate" "$tmp/mixed.err"' "the size mismatch was found only after detecting"
check '! grep -qE "^[^ ]*\.cc:[0-9]+" "$tmp/mixed.err"' "the message starts with a source location"
# Manifest problems.
cp -r "$tmp/stereo" "$tmp/noright"
sed -i '0,/"right": "view_000_right.png"/s//"rite": "view_000_right.png"/' "$tmp/noright/capture.json"
expect_bad "views\[0\].rite: unknown field" calibrate stereo --images "$tmp/noright" --plate "$plate" --out "$tmp/x.json"
expect_bad "kind: expected \"handeye\"" calibrate handeye --images "$tmp/stereo" --plate "$plate" --stereo "$tmp/calib.json" --out "$tmp/x.json"
rm "$tmp/mixed/view_005_left.png"
cp "$tmp/stereo/view_003_right.png" "$tmp/mixed/view_003_right.png"
expect_bad "view_005_left.png: image file missing" calibrate stereo --images "$tmp/mixed" --plate "$plate" --out "$tmp/x.json"
expect_bad "--camera: expected left or right" calibrate mono --camera middle --images "$tmp/stereo" --plate "$plate" --out "$tmp/x.json"
expect_bad "--kind: expected stereo, handeye or map" sim capture --scenario "$data/capture_circle.json" --out "$tmp/y" --kind mono
expect_bad "unknown calibrate subcommand" calibrate triple --images "$tmp/stereo"
# 6. A calibration that fails (a chessboard file for images of the circle plate): exit 1, the
# report says why per view and overall.
"$cli" calibrate mono --camera left --images "$tmp/stereo" --plate "$plates/chessboard_9x6.json" \
  --out "$tmp/never.json" >"$tmp/fail.out" 2>"$tmp/fail.err"
got=$?
check '[[ $got -eq 1 ]]' "calibrating with the wrong plate exited $got, expected 1"
check 'grep -q "chessboard not found" "$tmp/fail.out"' "the report does not say the chessboard was not found"
check 'grep -q "the same in 9 other images" "$tmp/fail.out"' "identical per-image messages are not collapsed"
check '[[ $(grep -c "chessboard not found" "$tmp/fail.out") -eq 1 ]]' "the same message is printed per image"
check 'grep -q "the plate description is probably wrong" "$tmp/fail.out"' "the report does not blame the plate file"
check 'grep -q "the detectors see instead: a circle-mark plate" "$tmp/fail.out"' "the report does not say what was seen instead"
check 'grep -q "Calibration failed (" "$tmp/fail.out"' "the report does not say the calibration failed"
check '[[ ! -e "$tmp/never.json" ]]' "a failed calibration wrote its output file"
exit $fail
