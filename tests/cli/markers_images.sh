#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `waymark-cli markers detect --images DIR`: a capture of two stereo views rendered here with
# `sim render` from a scenario with one AprilTag, one ArUco and one QRCM marker (the scenario
# kinds apriltag, aruco, qrcm), laid out as a capture directory (docs/capture.md). Every image
# on its own (no calibration), then the pairs with the true rig: the markers, their points at the
# true projections and the stereo poses; text and JSON output; bad input exits 2.
#   markers_images.sh WAYMARK_CLI MARKER_PAIR_TOOL DATA_DIR
set -u
cli="$1"
tool="$2"
data="$3"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

# Two views of the same markers at 1280 x 1024 (f = 1250 px), the second shifted and tilted.
cap="$tmp/capture"
mkdir -p "$cap"
views=("-57,0,350,180,0,0" "-40,20,360,183,-2,4")
manifest='{"format": "waymark-capture", "version": 1, "kind": "stereo", "source": "simulator", "views": ['
for i in 0 1; do
  n=$(printf "%03d" $i)
  if ! "$cli" sim render --scenario "$data/markers_kinds.json" --out "$tmp/r$i" \
       --view "${views[$i]}" --width 1280 --height 1024 >/dev/null 2>"$tmp/render.err"; then
    echo "FAIL: sim render of view $i: $(cat "$tmp/render.err")" >&2; exit 1
  fi
  cp "$tmp/r$i/left.png" "$cap/view_${n}_left.png"
  cp "$tmp/r$i/right.png" "$cap/view_${n}_right.png"
  cp "$tmp/r$i/ground_truth.json" "$cap/view_${n}_truth.json"
  [[ $i -gt 0 ]] && manifest+=", "
  manifest+="{\"left\": \"view_${n}_left.png\", \"right\": \"view_${n}_right.png\"}"
done
echo "$manifest]}" > "$cap/capture.json"
"$tool" rig "$tmp/r0/scenario.json" "$tmp/rig.json" || { echo "FAIL: no rig file" >&2; exit 1; }

# Tolerances from tests/integration/marker_scenario_sim_test.cc (same markers and optics):
# points within 0.51 px of their true projection (ArUco's, the largest: noise and sub-pixel
# sampling 0.15 px, the distortion's bending of the edges ~0.1 px, cornerSubPix's rounding of a
# blurred corner 0.23 px): bound 0.6 px, also without the calibration (the stand-in pinhole
# only adds the QRCM tiles' own sagitta of < 0.05 px); poses within 0.4 mm and 0.65°.
# Every image on its own, every type tried: exactly the three markers in each of the 4 images.
if "$cli" markers detect --images "$cap" --size-mm 50,qrcm=80 --json >"$tmp/mono.json" \
     2>"$tmp/mono.err"; then
  "$tool" check-capture "$cap" "$tmp/mono.json" 0.6 0.4 0.65 || {
    echo "FAIL: markers detect --images (every type, no calibration)" >&2; fail=1; }
else
  echo "FAIL: markers detect --images exited $?: $(cat "$tmp/mono.err")" >&2; fail=1
fi
grep -q '\[100%\] done' "$tmp/mono.err" || { echo "FAIL: no [100%] done on stderr" >&2; fail=1; }
# With the rig: both images of each pair and the stereo poses.
if "$cli" markers detect --images "$cap" --type apriltag,aruco,qrcm --size-mm 50,qrcm=80 \
     --calibration "$tmp/rig.json" --json >"$tmp/stereo.json" 2>"$tmp/stereo.err"; then
  "$tool" check-capture "$cap" "$tmp/stereo.json" 0.6 0.4 0.65 || {
    echo "FAIL: markers detect --images --calibration" >&2; fail=1; }
else
  echo "FAIL: markers detect --images --calibration exited $?: $(cat "$tmp/stereo.err")" >&2; fail=1
fi
# Text output: one line per image / view, one per marker.
"$cli" markers detect --images "$cap" --type apriltag --size-mm 50 >"$tmp/text.out" 2>/dev/null
grep -q '^view_000_left.png: 1 marker$' "$tmp/text.out" || {
  echo "FAIL: text output lacks 'view_000_left.png: 1 marker': $(cat "$tmp/text.out")" >&2; fail=1; }
grep -q '^  apriltag 17, quality [0-9.]*: corner_0 (' "$tmp/text.out" || {
  echo "FAIL: text output lacks the tag's corners: $(cat "$tmp/text.out")" >&2; fail=1; }
"$cli" markers detect --images "$cap" --type qrcm --size-mm 80 --calibration "$tmp/rig.json" \
  >"$tmp/text_stereo.out" 2>/dev/null
grep -q '^view 1 (view_001_left.png, view_001_right.png): 1 pose, 1 marker left, 1 marker right$' \
  "$tmp/text_stereo.out" || {
  echo "FAIL: stereo text output: $(cat "$tmp/text_stereo.out")" >&2; fail=1; }
grep -q '^  qrcm 7: camera_from_marker xyz_mm \[' "$tmp/text_stereo.out" || {
  echo "FAIL: stereo text output lacks the pose: $(cat "$tmp/text_stereo.out")" >&2; fail=1; }
# Nothing of the asked ids found: exit 1 with a message, the output still printed.
"$cli" markers detect --images "$cap" --type aruco --ids 1-3 --json >"$tmp/none.json" 2>"$tmp/none.err"
got=$?
[[ $got -eq 1 ]] || { echo "FAIL: no marker found exited $got, expected 1" >&2; fail=1; }
grep -q "no marker (aruco) found in any of the 4 images" "$tmp/none.err" || {
  echo "FAIL: no-marker message: $(cat "$tmp/none.err")" >&2; fail=1; }
grep -q "id 42 is not among the requested ids" "$tmp/none.json" || {
  echo "FAIL: the rejected id 42 is not named" >&2; fail=1; }
# Without --type, --ids leaves out the types that do not have those ids, and says so.
"$cli" markers detect --images "$cap" --ids 2,17,42 --size-mm 50 --json >"$tmp/ids.json" \
  2>"$tmp/ids.err"
got=$?
[[ $got -eq 0 ]] || { echo "FAIL: --ids 2,17,42 exited $got: $(cat "$tmp/ids.err")" >&2; fail=1; }
grep -q "not searching for fpm: ids: must be in \[5, 43\] for fpm, got 2" "$tmp/ids.err" || {
  echo "FAIL: --ids 2,17,42 does not say why fpm is left out: $(cat "$tmp/ids.err")" >&2; fail=1; }
grep -q '"fpm"' "$tmp/ids.json" && { echo "FAIL: --ids 2,17,42 still searched for fpm" >&2; fail=1; }
grep -q '"aruco"' "$tmp/ids.json" || { echo "FAIL: --ids 2,17,42 left out aruco" >&2; fail=1; }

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
expect_bad "--images: directory '$tmp/missing' does not exist" \
  markers detect --images "$tmp/missing"
expect_bad "is not a directory" markers detect --images "$cap/capture.json"
mkdir -p "$tmp/empty"; echo "x" > "$tmp/empty/notes.txt"
expect_bad "--images: no image files (png, jpg, bmp, tif, pgm) in '$tmp/empty'" \
  markers detect --images "$tmp/empty"
mkdir -p "$tmp/broken"; echo "not a png" > "$tmp/broken/a.png"
expect_bad "a.png: not a readable image" markers detect --images "$tmp/broken"
expect_bad "--type: unknown marker type 'apriltags' (one of artm-m, artm-b, qrcm, fpm, apriltag, aruco" \
  markers detect --images "$cap" --type apriltag,apriltags
expect_bad "markers detect: ids: must be in \[0, 586\] for apriltag" \
  markers detect --images "$cap" --type apriltag --ids 600
expect_bad "size-mm: must be a number > 0" markers detect --images "$cap" --size-mm -5
expect_bad "ids: must be in \[0, 99999\] for qrcm, got 100000" \
  markers detect --images "$cap" --ids 100000
expect_bad "has no capture.json; with --calibration the directory must be a capture directory" \
  markers detect --images "$tmp/broken" --calibration "$tmp/rig.json"
expect_bad "--calibration: file '$tmp/missing.json' does not exist" \
  markers detect --images "$cap" --calibration "$tmp/missing.json"
expect_bad "--size-mm: unknown marker type 'qr' in 'qr=80'" \
  markers detect --images "$cap" --size-mm 50,qr=80
expect_bad "--size-mm: must be a number > 0 or TYPE=MM entries (\"50,qrcm=80\"), got 'qrcm=0'" \
  markers detect --images "$cap" --size-mm qrcm=0
# A calibration of other cameras than the images'.
"$tool" render apriltag 0 "$tmp/other" >/dev/null 2>&1
expect_bad "the images are 1280 x 1024, but $tmp/other/calib.json calibrates cameras of 640 x 512" \
  markers detect --images "$cap" --calibration "$tmp/other/calib.json"
expect_bad "--images cannot be combined with --left" \
  markers detect --images "$cap" --left "$cap/view_000_left.png"
expect_bad "the rig of the --images form is --calibration" \
  markers detect --images "$cap" --calib "$tmp/rig.json"
expect_bad "--calibration belongs to the --images form" \
  markers detect --type fpm --image "$cap/view_000_left.png" --calibration "$tmp/rig.json"
exit $fail
