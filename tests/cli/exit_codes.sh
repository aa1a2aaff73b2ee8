#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Checks waymark-cli's exit status contract: 0 ok, 2 bad input (with a message), 1 failure.
set -u
cli="$1"
fail=0
expect() {
  local want="$1"; shift
  local err
  err=$("$cli" "$@" 2>&1 >/dev/null)
  local got=$?
  if [[ $got -ne $want ]]; then
    echo "FAIL: waymark-cli $* exited $got, expected $want" >&2
    fail=1
  fi
  if [[ $want -ne 0 && -z "$err" ]]; then
    echo "FAIL: waymark-cli $* printed no message on stderr" >&2
    fail=1
  fi
}
expect 0 --version
expect 0 demo
expect 0 demo --help
expect 2 no-such-command
expect 2 demo --no-such-option
expect 2 demo stray-argument
expect 2 demo --workstation
tmp=$(mktemp); echo '{"name": 1}' > "$tmp"
expect 2 demo --workstation "$tmp"
rm -f "$tmp"
expect 1 demo --workstation /nonexistent/dir/workstation.json
expect 2 experiment
expect 2 experiment no-such-experiment
expect 2 experiment handeye --robot bogus
expect 2 experiment handeye --poses 2
expect 2 experiment handeye --width 10
expect 2 experiment handeye --views 10
expect 2 experiment map-accuracy --maps bogus
expect 2 experiment map-accuracy --views 1
expect 2 experiment map-accuracy --handeye-images bogus
expect 2 experiment map-accuracy --moved-mm -1
expect 2 experiment map-accuracy --bad-views 11
expect 2 experiment map-accuracy --calibration /nonexistent/calibration.json
expect 2 experiment map-accuracy --calibration x.json --calibration-views 12
expect 2 experiment map-accuracy stray-argument
expect 2 experiment stereo-accuracy --views 0
expect 2 experiment stereo-accuracy --views 3
expect 2 experiment stereo-accuracy --robot perfect
expect 2 experiment stereo-accuracy --width 100
tmp=$(mktemp); echo '{"no_such_field": 1}' > "$tmp"
expect 2 experiment stereo-accuracy --scenario "$tmp"
rm -f "$tmp"
expect 2 experiment marker-accuracy
expect 2 experiment marker-accuracy --type bogus
expect 2 experiment marker-accuracy --type fpm --static 1
expect 2 experiment marker-accuracy --type fpm --heights 10
expect 2 experiment marker-accuracy --type fpm --scenes 5
expect 2 experiment marker-clutter --type fpm
expect 2 experiment marker-clutter --scenes 0
exit $fail
