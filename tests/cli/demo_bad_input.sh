#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `waymark-cli demo`: bad input exits 2 with a message naming the option, before any rendering.
# Also --json on a run that cannot start leaves stdout empty.
#   demo_bad_input.sh WAYMARK_CLI
set -u
cli="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

# expect STATUS PATTERN ARGS...: exit status and a stderr line matching PATTERN.
expect() {
  local status="$1" pattern="$2"; shift 2
  timeout 60 "$cli" "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  if [[ $got -ne $status ]]; then
    echo "FAIL: waymark-cli $* exited $got, expected $status: $(cat "$tmp/err")" >&2; fail=1
  elif ! grep -q -- "$pattern" "$tmp/err"; then
    echo "FAIL: waymark-cli $* said '$(cat "$tmp/err")', expected /$pattern/" >&2; fail=1
  fi
}

db=(--db "$tmp/w.db")
expect 2 "no positional arguments, got 'now'" demo now "${db[@]}"
expect 2 "--bogus" demo --bogus "${db[@]}"
expect 2 "--resolution: expected WIDTHxHEIGHT" demo --resolution 640 "${db[@]}"
expect 2 "--resolution: expected WIDTHxHEIGHT" demo --resolution 640x "${db[@]}"
expect 2 "--resolution: expected WIDTHxHEIGHT" demo --resolution axb "${db[@]}"
expect 2 "--resolution (width_px: must be in \[160, 8192\], got 100)" \
  demo --resolution 100x80 "${db[@]}"
expect 2 "--seed must be >= 0, got -3" demo --seed -3 "${db[@]}"
expect 2 "--seed" demo --seed one "${db[@]}"
expect 2 "--db needs a path" demo --db ""
expect 2 "no positional arguments, got '3'" demo --quick 3 "${db[@]}"
echo '{"name": "x"}' >"$tmp/workstation.json"
expect 2 "workstation.json" demo --workstation "$tmp/workstation.json" "${db[@]}" --json
[[ -s "$tmp/out" ]] && { echo "FAIL: --json printed something for bad input" >&2; fail=1; }
# Nothing was created by bad input.
[[ -e "$tmp/w.db" ]] && { echo "FAIL: bad input created the store" >&2; fail=1; }
exit $fail
