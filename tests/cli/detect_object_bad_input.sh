#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `waymark-cli detect object`: bad input exits 2 with a message naming what to fix, before any
# long work (no shape model is built). Missing files are environment errors (exit 1).
#   detect_object_bad_input.sh WAYMARK_CLI DEMO_CAD_OBJ
set -u
cli="$1"
cad="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

# expect STATUS PATTERN ARGS...: exit status and a stderr line matching PATTERN.
expect() {
  local status="$1" pattern="$2"; shift 2
  "$cli" "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  if [[ $got -ne $status ]]; then
    echo "FAIL: waymark-cli $* exited $got, expected $status: $(cat "$tmp/err")" >&2; fail=1
  elif ! grep -q -- "$pattern" "$tmp/err"; then
    echo "FAIL: waymark-cli $* said '$(cat "$tmp/err")', expected /$pattern/" >&2; fail=1
  fi
}

printf 'P5\n4 4\n255\n%s' "$(head -c 16 /dev/zero | tr '\0' 'x')" >"$tmp/img.pgm"
echo '{"not": "a calibration"}' >"$tmp/rig.json"
touch "$tmp/file"
all=(--cad "$cad" --calibration "$tmp/rig.json" --left "$tmp/img.pgm" --right "$tmp/img.pgm")

expect 2 "needs one action" detect
expect 2 "unknown action 'thing'" detect thing
expect 2 "--method: unknown method 'ect'" detect object "${all[@]}" --method ect
expect 2 "--cad" detect object --calibration "$tmp/rig.json" --left a.png --right b.png
expect 2 "--calibration" detect object --cad "$cad" --left a.png --right b.png
expect 2 "--right" detect object --cad "$cad" --calibration "$tmp/rig.json" --left a.png
expect 2 "unknown option\|--bogus" detect object "${all[@]}" --bogus 1
expect 2 "--model-cache: '.*' exists and is not a folder" detect object "${all[@]}" \
  --model-cache "$tmp/file"
expect 2 "rig.json" detect object "${all[@]}"
expect 1 "no-such-rig.json" detect object --cad "$cad" --calibration "$tmp/no-such-rig.json" \
  --left a.png --right b.png
exit $fail
