#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Every registered command and every subcommand its usage names takes --help (and -h): the
# command's usage on stdout, exit 0, nothing run. Commands come from `waymark-cli --help`,
# subcommands from the "waymark-cli NAME SUB" lines of each usage, so a new one is covered
# as soon as it is documented.
set -u
cli="$1"
fail=0
seen=()

expect_usage() {
  local usage="$1"; shift
  local out err got
  out=$("$cli" "$@" 2>/tmp/help_everywhere_err.$$)
  got=$?
  err=$(cat /tmp/help_everywhere_err.$$)
  if [[ $got -ne 0 ]]; then
    echo "FAIL: waymark-cli $* exited $got, expected 0: $err" >&2; fail=1; return
  fi
  if [[ "$out" != "$usage" ]]; then
    echo "FAIL: waymark-cli $* did not print the command's usage: $out" >&2; fail=1
  fi
  if [[ -n "$err" ]]; then
    echo "FAIL: waymark-cli $* wrote to stderr: $err" >&2; fail=1
  fi
  seen+=("$*")
}

commands=$("$cli" --help | sed -n '/^Commands:/,/^$/p' | awk 'NR > 1 && NF > 0 {print $1}')
if [[ -z "$commands" ]]; then echo "FAIL: waymark-cli --help lists no commands" >&2; exit 1; fi
for command in $commands; do
  usage=$("$cli" "$command" --help)
  if ! grep -q "Usage" <<<"$usage"; then
    echo "FAIL: waymark-cli $command --help has no Usage line" >&2; fail=1
  fi
  expect_usage "$usage" "$command" --help
  expect_usage "$usage" "$command" -h
  # "waymark-cli NAME SUB ..." lines, and "  SUB ..." lines of a usage that lists its
  # subcommands in a table (db). A word taken for a subcommand that is none still must answer
  # --help with the usage, so taking too many is harmless.
  subs=$( { grep -o "waymark-cli $command [a-z][a-z0-9-]*" <<<"$usage" | awk '{print $3}';
            grep -oE "^  [a-z][a-z0-9-]*( |$)" <<<"$usage" | awk '{print $1}' |
              grep -v "^waymark-cli$"; } | sort -u)
  for sub in $subs; do
    expect_usage "$usage" "$command" "$sub" --help
    # After other options, even unknown ones; before one missing its value.
    expect_usage "$usage" "$command" "$sub" --no-such-option -h --out
  done
done
rm -f /tmp/help_everywhere_err.$$

# The subcommands the issue named are among those found (the discovery itself works).
for must in "calibrate stereo --help" "db info --help" "sim capture --help" \
            "experiment handeye --help" "experiment marker-accuracy --help" \
            "markers detect --help" "sim schema --help"; do
  found=0
  for s in "${seen[@]}"; do [[ "$s" == "$must" ]] && found=1; done
  if [[ $found -eq 0 ]]; then echo "FAIL: waymark-cli $must was not checked" >&2; fail=1; fi
done
echo "checked ${#seen[@]} help invocations:"
printf '  %s\n' "${seen[@]}"
exit $fail
