#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Contract of `waymark-cli cad info`: the demo part (OBJ) and a STEP part written by OCCT
# (cad_step_writer) give their extent, triangles, fingerprint, holes and feature hole, as text
# and JSON; bad input (empty, unknown type, wrong unit, broken STEP, bad options) exits 2 with a
# message naming the file or option; a missing file exits 1.
set -u
cli="$1"
step_writer="$2"
demo_obj="$3"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2" >&2; fail=1; fi; }

out=$("$cli" cad info "$demo_obj")
check '[[ $? -eq 0 ]]' "cad info on the demo part exited non-zero"
check 'grep -q "extent: 100.000 x 60.000 x 20.000 mm" <<<"$out"' "demo extent: $out"
check 'grep -q "fingerprint: [0-9a-f]\{16\}$" <<<"$out"' "demo fingerprint: $out"
check 'grep -q "holes: 3, largest rim first" <<<"$out"' "demo holes: $out"
check 'grep -q "#0  centre (0.000, 0.000, 0.000) mm  axis (0.0000, 0.0000, 1.0000)  Ø 9.000 mm" <<<"$out"' \
  "demo chamfer rim: $out"
check 'grep -q "feature hole: #0, Ø 9.000 mm at (0.000, 0.000, 0.000) mm" <<<"$out"' "demo feature: $out"
json=$("$cli" cad info "$demo_obj" --json)
check '[[ $? -eq 0 ]]' "cad info --json exited non-zero"
check 'grep -q "\"feature_hole\": 0" <<<"$json"' "JSON feature_hole: $json"
check 'grep -q "\"diameter_mm\": 9.0" <<<"$json"' "JSON diameter: $json"
check 'grep -q "\"format\": \"obj\"" <<<"$json"' "JSON format: $json"
# The same fingerprint in text and JSON, and on a second run.
fp=$(grep -o "fingerprint: [0-9a-f]*" <<<"$out" | awk '{print $2}')
check 'grep -q "\"fingerprint\": \"$fp\"" <<<"$json"' "JSON fingerprint differs from the text one"

# STEP, in mm and in metres: the same part.
"$step_writer" "$tmp/part.step" MM && "$step_writer" "$tmp/part_m.stp" M
check '[[ $? -eq 0 ]]' "cad_step_writer failed"
step=$("$cli" cad info "$tmp/part.step")
check '[[ $? -eq 0 ]]' "cad info on the STEP part exited non-zero"
check 'grep -q "extent: 100.000 x 60.000 x 20.000 mm" <<<"$step"' "STEP extent: $step"
check 'grep -q "tessellation: chordal 0.0100 mm, angular 5.00 deg" <<<"$step"' "STEP tolerances: $step"
check 'grep -q "feature hole: #0, Ø 9.000 mm at (0.000, 0.000, 0.000) mm, axis (0.0000, 0.0000, 1.0000)" <<<"$step"' \
  "STEP feature: $step"
step_m=$("$cli" cad info "$tmp/part_m.stp" --unit inch)
check 'grep -q "extent: 100.000 x 60.000 x 20.000 mm" <<<"$step_m"' "STEP in metres extent: $step_m"
check 'grep -q "unit: 1000.000000 mm per file unit (stated by the STEP file)" <<<"$step_m"' \
  "STEP in metres unit: $step_m"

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
: >"$tmp/empty.stl"
expect_bad "empty.stl' is empty (0 bytes)" cad info "$tmp/empty.stl"
echo "0" >"$tmp/part.dxf"
expect_bad "unknown file type '.dxf'" cad info "$tmp/part.dxf"
expect_bad "the part is 100000.0 mm long.*if the file is in millimetres, pass --unit mm" \
  cad info "$demo_obj" --unit m
echo "ISO-10303-21; garbage" >"$tmp/broken.step"
expect_bad "broken.step' cannot be read as STEP" cad info "$tmp/broken.step"
printf 'v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 3 2\nf 1 2 4\n' >"$tmp/open.obj"
expect_bad "the surface is not closed" cad info "$tmp/open.obj"
expect_bad "unit: expected mm, m, inch or um, got 'furlong'" cad info "$demo_obj" --unit furlong
expect_bad "chordal_tolerance_mm: must be in" cad info "$tmp/part.step" --chordal-mm 0
expect_bad "chordal-mm: expected a number" cad info "$tmp/part.step" --chordal-mm fine
expect_bad "expected \`cad info FILE\`" cad info
expect_bad "unknown action 'show'" cad show "$demo_obj"
"$cli" cad info "$tmp/missing.step" >/dev/null 2>"$tmp/err"
check '[[ $? -eq 1 ]]' "a missing file should exit 1"
check 'grep -q "missing.step. does not exist" "$tmp/err"' "missing file message: $(cat "$tmp/err")"
exit $fail
