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
  # Stereo: the poses of the marker within 2 mm and 1 degree of the truth. The rig is the true
  # one, so this bounds only the detection: corner/centre noise of a few 0.1 px at 0.3 m over
  # an 80 mm baseline gives well under a millimetre.
  if "$cli" markers detect --type "$type" --left "$dir/left.png" --right "$dir/right.png" \
       --calib "$dir/calib.json" >"$dir/stereo.json" 2>"$dir/stereo.err"; then
    "$tool" check "$dir" "$dir/stereo.json" 2.0 1.0 || {
      echo "FAIL: markers detect --type $type (stereo) did not find the marker" >&2; fail=1; }
  else
    echo "FAIL: markers detect --type $type (stereo) exited $?: $(cat "$dir/stereo.err")" >&2
    fail=1
  fi
  # Monocular, left image only: PnP of the same points; depth is the weak direction.
  if "$cli" markers detect --type "$type" --image "$dir/left.png" --calib "$dir/calib.json" \
       >"$dir/mono.json" 2>"$dir/mono.err"; then
    "$tool" check "$dir" "$dir/mono.json" 5.0 2.0 || {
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
expect_bad "ids: must be in \[5, " \
  markers detect --type fpm --ids 1-2 --image "$d/left.png" --calib "$d/calib.json"
expect_bad "missing.png: image file missing" \
  markers detect --type fpm --image "$tmp/missing.png" --calib "$d/calib.json"
expect_bad "either --image (one camera) or --left and --right" \
  markers detect --type fpm --image "$d/left.png" --left "$d/left.png" --calib "$d/calib.json"
expect_bad "size-mm" markers detect --type fpm --size-mm 0 --image "$d/left.png" --calib "$d/calib.json"
exit $fail
