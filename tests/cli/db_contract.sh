#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Contract of `waymark-cli db`: exit 0 on success, 2 on bad input (with a message naming what
# is wrong), 1 on failures of the outside world (missing, damaged or newer databases).
# Usage: db_contract.sh WAYMARK_CLI DATA_DIR
set -u
cli="$1"
data="$2"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fail=0
out=""
expect() {
  local want="$1"; shift
  local err
  out=$("$cli" "$@" 2>"$tmp/stderr")
  local got=$?
  err=$(cat "$tmp/stderr")
  if [[ $got -ne $want ]]; then
    echo "FAIL: waymark-cli $* exited $got, expected $want; stderr: $err" >&2
    fail=1
  fi
  if [[ $want -ne 0 && -z "$err" ]]; then
    echo "FAIL: waymark-cli $* printed no message on stderr" >&2
    fail=1
  fi
}
expect_out() {  # the last command's stdout must match a regular expression
  if ! [[ "$out" =~ $1 ]]; then
    echo "FAIL: output does not match '$1': $out" >&2
    fail=1
  fi
}
db="$tmp/w.db"

# Success paths.
expect 0 db --db "$db" import-map "$data/map_m2o.json"
expect_out "imported map 1 from .*; created its workstation; created its CAD model record; created 2 marker"
expect 0 db --db "$db" info
expect_out "maps: +1 \(4 observations\)"
expect 0 db info --db "$db" --json
expect_out '"maps": 1'
expect 0 db --db "$db" check
expect_out "^ok"
expect 0 db --db "$db" export-map 1 --json
expect_out '"rejection_reason": "disagrees with the map by 2.4 mm"'
expect 0 db --db "$db" export-map 1 --out "$tmp/exported.json"
expect 0 db --db "$db" import-map "$tmp/exported.json"
expect_out "imported map 2"
expect 0 db --db "$db" backup "$tmp/backup.db"
expect 0 db --db "$tmp/backup.db" info
expect_out "maps: +2"
expect 0 db --db "$db" gc-images --min-age-hours 0
expect_out "removed 0 unreferenced"

expect 0 db --db "$db" --read-only info
expect_out "maps: +2"

# The default location follows XDG_DATA_HOME.
XDG_DATA_HOME="$tmp/xdg" expect 0 db import-map "$data/map_m2o.json"
[[ -f "$tmp/xdg/waymark/waymark.db" ]] || { echo "FAIL: default database not created" >&2; fail=1; }
XDG_DATA_HOME="$tmp/xdg" expect 0 db info
expect_out "$tmp/xdg/waymark/waymark.db"

# Bad input: exit 2.
expect 2 db
expect 2 db --db "$db" frobnicate
expect 2 db --db "$db" export-map
expect 2 db --db "$db" export-map abc
expect 2 db --db "$db" export-map 999
expect 2 db --db "$db" export-map 1 2
expect 2 db --db "$db" check --json
expect 2 db --db "$db" info --no-such-option
expect 2 db --db
expect 2 db --db "$db" backup "$tmp/backup.db"   # never overwrites
expect 2 db --db "$db" gc-images --min-age-hours soon
echo '{"format": "waymark-map", "format_version": 1' > "$tmp/broken.json"
expect 2 db --db "$db" import-map "$tmp/broken.json"
sed 's/"view_index": 1, "marker": {"type": "artm-m", "code": 4/"view_index": -1, "marker": {"type": "artm-m", "code": 4/' \
  "$data/map_m2o.json" > "$tmp/negative_view.json"
expect 2 db --db "$db" import-map "$tmp/negative_view.json"
grep -q "view_index: must be >= 0, got -1" "$tmp/stderr" || { echo "FAIL: field not named: $(cat "$tmp/stderr")" >&2; fail=1; }

# Failures of the outside world: exit 1.
expect 1 db --db "$tmp/missing.db" info
expect 1 db --db "$tmp/no/such/dir/w.db" import-map "$data/map_m2o.json"
expect 1 db --db "$db" import-map "$tmp/no-such-file.json"
cp "$db" "$tmp/newer.db"
sqlite3 "$tmp/newer.db" "PRAGMA user_version = 42;"
expect 1 db --db "$tmp/newer.db" info
grep -q "schema version 42" "$tmp/stderr" || { echo "FAIL: newer schema not named" >&2; fail=1; }
head -c 3000 /dev/urandom > "$tmp/garbage.db"
expect 1 db --db "$tmp/garbage.db" check
grep -q "damaged" "$tmp/stderr" || { echo "FAIL: damage not reported" >&2; fail=1; }
expect 1 db --db "$db" --read-only import-map "$data/map_m2o.json"
grep -q "read-only" "$tmp/stderr" || { echo "FAIL: read-only not reported" >&2; fail=1; }
# A referenced image whose file is missing: check reports it and exits 1.
hash=$(printf 'a%.0s' $(seq 64))
sqlite3 "$db" "INSERT INTO images VALUES('$hash', 10, '2026-12-01T10:00:00.000000Z');
               UPDATE map_observations SET image = '$hash' WHERE id = 1;"
expect 1 db --db "$db" check
expect_out "image $hash is referenced"
exit $fail
