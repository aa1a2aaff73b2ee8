#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# scripts/check-format on deliberately misformatted and formatted temporary files: lists the
# bad one with the fix hint and exits 1, passes formatted files, --fix formats in place, and
# a missing file is bad input (exit 2).
#   check_format.sh SOURCE_DIR
set -u
script="$1/scripts/check-format"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
printf 'int  f( int a ){return a*2;}\n' >"$tmp/bad.cc"
printf 'int f(int a) { return a * 2; }\n' >"$tmp/good.cc"
printf 'not C++, skipped\n' >"$tmp/notes.txt"
# Lines of 101 and 89 columns: the repository's 100-column limit, not clang-format's default 80.
printf 'int g() { return %s; }\n' "$(printf '1 + %.0s' $(seq 1 20))1" >"$tmp/long.cc"
printf 'int g() { return %s; }\n' "$(printf '1 + %.0s' $(seq 1 17))1" >"$tmp/ninety.cc"

out=$("$script" "$tmp/good.cc" "$tmp/ninety.cc" "$tmp/notes.txt" 2>&1); got=$?
[[ $got -eq 0 ]] || { echo "FAIL: formatted files: exit $got: $out" >&2; fail=1; }

out=$("$script" "$tmp/good.cc" "$tmp/bad.cc" "$tmp/long.cc" 2>&1); got=$?
[[ $got -eq 1 ]] || { echo "FAIL: misformatted files: exit $got, expected 1" >&2; fail=1; }
grep -q "2 of 3 files are not formatted" <<<"$out" || { echo "FAIL: count: $out" >&2; fail=1; }
grep -q "^  $tmp/bad.cc$" <<<"$out" || { echo "FAIL: bad.cc not listed: $out" >&2; fail=1; }
grep -q "^  $tmp/long.cc$" <<<"$out" || { echo "FAIL: long.cc not listed: $out" >&2; fail=1; }
grep -q "good.cc$" <<<"$out" && { echo "FAIL: good.cc listed: $out" >&2; fail=1; }
grep -q "^Fix: scripts/check-format --fix " <<<"$out" || { echo "FAIL: no fix hint: $out" >&2; fail=1; }

"$script" --fix "$tmp/bad.cc" "$tmp/long.cc" >/dev/null 2>&1 || { echo "FAIL: --fix failed" >&2; fail=1; }
[[ "$(cat "$tmp/bad.cc")" == "int f(int a) { return a * 2; }" ]] || {
  echo "FAIL: --fix did not format bad.cc: $(cat "$tmp/bad.cc")" >&2; fail=1; }
"$script" "$tmp/bad.cc" "$tmp/long.cc" >/dev/null 2>&1 || { echo "FAIL: still unformatted after --fix" >&2; fail=1; }

"$script" "$tmp/missing.cc" >/dev/null 2>&1; got=$?
[[ $got -eq 2 ]] || { echo "FAIL: missing file: exit $got, expected 2" >&2; fail=1; }
exit $fail
