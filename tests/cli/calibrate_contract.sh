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
for f in calib.json stereo.yaml ros/left.yaml ros/right.yaml; do
  check '[[ -s "$tmp/$f" ]]' "calibrate stereo did not write $f"
done
# Bounds at 640 x 512 (fx = 625 px), 10 views: the stereo file carries no per-parameter sigma,
# so these are about five times what this seed gives (fx 0.02 %, cx/cy 0.23 px, right_from_left
# 0.11 mm / 0.01 deg): focal length 0.2 %, principal point 1.5 px, 0.5 mm / 0.05 deg. The
# full-size accuracy targets belong to the stereo-accuracy experiment.
"$checker" stereo "$tmp/calib.json" "$tmp/stereo/ground_truth.json" 0.002 1.5 0.5 0.05 || {
  echo "FAIL: stereo calibration is not close to the ground truth" >&2; fail=1; }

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
# Manifest problems.
cp -r "$tmp/stereo" "$tmp/noright"
sed -i '0,/"right": "view_000_right.png"/s//"rite": "view_000_right.png"/' "$tmp/noright/capture.json"
expect_bad "views\[0\].rite: unknown field" calibrate stereo --images "$tmp/noright" --plate "$plate" --out "$tmp/x.json"
expect_bad "kind: expected \"handeye\"" calibrate handeye --images "$tmp/stereo" --plate "$plate" --stereo "$tmp/calib.json" --out "$tmp/x.json"
rm "$tmp/mixed/view_005_left.png"
cp "$tmp/stereo/view_003_right.png" "$tmp/mixed/view_003_right.png"
expect_bad "view_005_left.png: image file missing" calibrate stereo --images "$tmp/mixed" --plate "$plate" --out "$tmp/x.json"
expect_bad "--camera: expected left or right" calibrate mono --camera middle --images "$tmp/stereo" --plate "$plate" --out "$tmp/x.json"
expect_bad "--kind: expected stereo or handeye" sim capture --scenario "$data/capture_circle.json" --out "$tmp/y" --kind mono
expect_bad "unknown calibrate subcommand" calibrate triple --images "$tmp/stereo"
# 6. A calibration that fails (a chessboard file for images of the circle plate): exit 1, the
# report says why per view and overall.
"$cli" calibrate mono --camera left --images "$tmp/stereo" --plate "$plates/chessboard_9x6.json" \
  --out "$tmp/never.json" >"$tmp/fail.out" 2>"$tmp/fail.err"
got=$?
check '[[ $got -eq 1 ]]' "calibrating with the wrong plate exited $got, expected 1"
check 'grep -q "chessboard not found" "$tmp/fail.out"' "the report does not say the chessboard was not found"
check 'grep -q "Calibration failed (" "$tmp/fail.out"' "the report does not say the calibration failed"
check '[[ ! -e "$tmp/never.json" ]]' "a failed calibration wrote its output file"
exit $fail
