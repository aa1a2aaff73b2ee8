#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Contract of `waymark-cli sim render`: writes the stereo pair, ground truth and the scenario
# used; bad input exits 2 with a message naming the field or option. Also `sim capture --kind
# stereo` with a 16 mm lens on 3.45 µm pixels (issue 12): every view shows the whole plate to the
# detectors in both cameras, and a plate larger than the shared view is refused.
set -u
cli="$1"
scenario="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2" >&2; fail=1; fi; }

"$cli" sim render --scenario "$scenario" --out "$tmp/out" --width 160 --height 128 >"$tmp/stdout"
check '[[ $? -eq 0 ]]' "render exited non-zero"
for f in left.png right.png ground_truth.json scenario.json; do
  check '[[ -s "$tmp/out/$f" ]]' "$f missing or empty"
done
# PNG signature and size (IHDR width/height, big endian) of the left image.
check '[[ "$(head -c 8 "$tmp/out/left.png" | od -An -tx1 | tr -d " \n")" == "89504e470d0a1a0a" ]]' \
  "left.png is not a PNG"
check '[[ "$(dd if="$tmp/out/left.png" bs=1 skip=16 count=8 2>/dev/null | od -An -tx1 | tr -d " \n")" == "000000a000000080" ]]' \
  "left.png is not 160 x 128"
check 'grep -q "\"world_from_left\"" "$tmp/out/ground_truth.json"' "ground truth lacks world_from_left"
check 'grep -q "\"mark_3_3\"" "$tmp/out/ground_truth.json"' "ground truth lacks the plate marks"
check 'grep -q "\"width_px\": 160" "$tmp/out/scenario.json"' "scenario used lacks the resolution"
# The scenario written back renders again (it is a complete, valid scenario).
"$cli" sim render --scenario "$tmp/out/scenario.json" --out "$tmp/again" >/dev/null 2>&1 || {
  echo "FAIL: the written scenario.json does not render" >&2; fail=1; }
# Same scenario and seed: same images.
check 'cmp -s "$tmp/out/left.png" "$tmp/again/left.png"' "render is not deterministic"
# A robot pose moves the camera (UR pose: metres and rotation vector).
"$cli" sim render --scenario "$scenario" --out "$tmp/robot" --width 160 --height 128 \
  --robot-pose 0.0,0.62,0.55,3.14159,0,0 >/dev/null
check '[[ $? -eq 0 ]]' "render with --robot-pose failed"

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
echo '{"cameras": {"left": {"focal_length_mm": -3}}}' >"$tmp/bad.json"
expect_bad "cameras.left.focal_length_mm: must be > 0, got -3" sim render --scenario "$tmp/bad.json" --out "$tmp/x"
echo '{"noise": {"reed_noise_dn": 1}}' >"$tmp/unknown.json"
expect_bad "noise.reed_noise_dn: unknown field" sim render --scenario "$tmp/unknown.json" --out "$tmp/x"
expect_bad "out" sim render --scenario "$scenario"
expect_bad "robot-pose" sim render --scenario "$scenario" --out "$tmp/x" --robot-pose 1,2,3
expect_bad "width" sim render --scenario "$scenario" --out "$tmp/x" --width 100
expect_bad "unknown sim subcommand" sim paint

# sim capture, 16 mm lens on 3.45 µm pixels (2560 x 2048 rendered at 320 x 256): the plan says
# every placement is seen whole, and the calibration finds all 49 marks in both images of every
# view (before the planner, the same 12 views showed all 49 marks in both cameras in none, and at
# 640 x 512 the plate was lost by at least one camera in 16 of 20 views).
data="$(cd "$(dirname "$0")" && pwd)/data"
"$cli" sim capture --scenario "$data/capture_16mm.json" --out "$tmp/c16" --kind stereo --views 12 \
  --width 320 --height 256 >"$tmp/c16.out" 2>"$tmp/c16.err"
check '[[ $? -eq 0 ]]' "sim capture with the 16 mm lens failed: $(cat "$tmp/c16.err")"
check 'grep -q "12 placements of .plate. (4 flat, 8 tilted .*each seen whole by both cameras" "$tmp/c16.out"' \
  "sim capture does not report its placements: $(cat "$tmp/c16.out")"
check 'grep -q "\[100%\] done" "$tmp/c16.err"' "sim capture progress stops short of 100 %"
"$cli" calibrate stereo --images "$tmp/c16" --plate "$tmp/c16/plate.json" --out "$tmp/c16.json" \
  >"$tmp/c16_calib.out" 2>/dev/null
whole=$(grep -cE '^\| [0-9]+ \| 49 \| [0-9.]+ \| 49 \| [0-9.]+ \| [0-9.]+ \| ok \|$' "$tmp/c16_calib.out")
check '[[ $whole -eq 12 ]]' "only $whole of 12 views show all 49 marks in both cameras: $(cat "$tmp/c16_calib.out")"
# A board larger than the view both cameras share: exit 2, the sizes in the message, nothing written.
cat >"$tmp/big_board.json" <<'JSON'
{"cameras": {"left": {"focal_length_mm": 16, "pixel_size_um": 3.45},
             "right": {"focal_length_mm": 16, "pixel_size_um": 3.45}},
 "workstation": {"parts": [], "patterns": [
   {"name": "big_board", "kind": "chessboard",
    "chessboard": {"squares_x": 13, "squares_y": 10, "square_mm": 30}}]}}
JSON
expect_bad "big_board.json: plate 'big_board' (410.0 x 320.0 mm with its border) cannot be seen whole by both cameras" \
  sim capture --scenario "$tmp/big_board.json" --out "$tmp/big" --kind stereo --width 320 --height 256
check '[[ ! -e "$tmp/big" ]]' "a refused capture left its directory behind"
exit $fail
