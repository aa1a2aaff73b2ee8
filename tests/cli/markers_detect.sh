#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `waymark-cli markers detect` finds the marker of every type its --help lists, on a stereo
# pair the simulator rendered (640 x 512, noise and defocus), with the pose of the truth; and
# the monocular --image form. Bad input exits 2 with a message naming what to fix.
#   markers_detect.sh WAYMARK_CLI MARKER_PAIR_TOOL
set -u
cli="$1"
tool="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

types=$("$cli" markers --help | sed -n 's/^  Types: \(.*\)\.$/\1/p' | tr -d ',')
if [[ -z "$types" ]]; then echo "FAIL: markers --help lists no types" >&2; exit 1; fi
count=0
for type in $types; do
  count=$((count + 1))
  dir="$tmp/$type"
  if ! "$tool" render "$type" 5 "$dir"; then
    echo "FAIL: could not render a $type marker" >&2; fail=1; continue
  fi
  # Stereo: the rig is the true one, so only the detection's point noise counts. At z = 0.3 m,
  # f = 1250 px and an 80 mm baseline a disparity error of 1 px is z^2 / (f b) = 0.9 mm of
  # depth; points good to 0.3 px (3 sigma of ~0.1 px) give 0.27 mm per point, less after the
  # fit of 4-5 points: bound 0.5 mm, and 0.5° (0.27 mm over the 48 mm between the points).
  if "$cli" markers detect --type "$type" --left "$dir/left.png" --right "$dir/right.png" \
       --calib "$dir/calib.json" >"$dir/stereo.json" 2>"$dir/stereo.err"; then
    "$tool" check "$dir" "$dir/stereo.json" 0.5 0.5 || {
      echo "FAIL: markers detect --type $type (stereo) did not find the marker" >&2; fail=1; }
  else
    echo "FAIL: markers detect --type $type (stereo) exited $?: $(cat "$dir/stereo.err")" >&2
    fail=1
  fi
  # Monocular, left image only: PnP of the same points; depth is the weak direction: 0.3 px on
  # a ~250 px marker is 0.3 / 250 of the 300 mm distance, 0.36 mm: bound 1 mm, and 0.5°.
  if "$cli" markers detect --type "$type" --image "$dir/left.png" --calib "$dir/calib.json" \
       >"$dir/mono.json" 2>"$dir/mono.err"; then
    "$tool" check "$dir" "$dir/mono.json" 1.0 0.5 || {
      echo "FAIL: markers detect --type $type --image did not find the marker" >&2; fail=1; }
  else
    echo "FAIL: markers detect --type $type --image exited $?: $(cat "$dir/mono.err")" >&2
    fail=1
  fi
done
if [[ $count -ne 6 ]]; then echo "FAIL: expected 6 marker types, --help lists $count" >&2; fail=1; fi

# Ids: a marker of another id is left out and named among the rejected candidates.
"$cli" markers detect --type fpm --ids 6-8 --left "$tmp/fpm/left.png" --right "$tmp/fpm/right.png" \
  --calib "$tmp/fpm/calib.json" >"$tmp/ids.json" 2>/dev/null
grep -q '"markers": \[\]' "$tmp/ids.json" || { echo "FAIL: --ids 6-8 still reports id 5" >&2; fail=1; }
grep -q "id 5 is not among the requested ids" "$tmp/ids.json" || {
  echo "FAIL: --ids 6-8 does not say why id 5 was left out" >&2; fail=1; }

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
d="$tmp/fpm"
expect_bad "unknown marker type 'bogus' (one of artm-m, artm-b, qrcm, fpm, apriltag, aruco)" \
  markers detect --type bogus --image "$d/left.png" --calib "$d/calib.json"
# (before any file is read: the files here do not exist)
expect_bad "markers detect: ids: must be in \[5, " \
  markers detect --type fpm --ids 1-2 --image "$tmp/missing.png" --calib "$tmp/missing.json"
expect_bad "missing.png: image file missing" \
  markers detect --type fpm --image "$tmp/missing.png" --calib "$d/calib.json"
expect_bad "either --image (one camera) or --left and --right" \
  markers detect --type fpm --image "$d/left.png" --left "$d/left.png" --calib "$d/calib.json"
expect_bad "size-mm" markers detect --type fpm --size-mm 0 --image "$d/left.png" --calib "$d/calib.json"
exit $fail
