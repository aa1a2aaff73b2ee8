#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Contract of `waymark-cli map build|show|check` at 640 x 512 on a scenario of four ArUco markers
# (tests/cli/data/map_aruco.json, M2M: marker 10 stands for the object): the live run through
# the simulated robot and cameras, saved into a new store; a rebuild archives the first map;
# `map show` text and JSON; `map check` holds for the untouched scene and names a marker moved by
# 5 mm (exit 1); bad input exits 2 with a message naming the option or file.
#   map_contract.sh CLI MAP_CELL_TOOL DATA_DIR [bad-input]
# With `bad-input` only the refusals that need no built map (exit 2 before any rendering).
set -u
cli="$1"
tool="$2"
data="$3"
mode="${4:-all}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2" >&2; fail=1; fi; }
run() {  # a command that must succeed, its output shown on failure
  if ! "$@" >"$tmp/last.out" 2>"$tmp/last.err"; then
    echo "FAIL: $* exited $?" >&2; cat "$tmp/last.out" "$tmp/last.err" >&2; fail=1; return 1
  fi
}
expect_code() {  # expect_code CODE PATTERN ARGS...: exit CODE and PATTERN on stdout or stderr
  local code="$1" pattern="$2"; shift 2
  "$cli" "$@" >"$tmp/last.out" 2>"$tmp/last.err"
  local got=$?
  if [[ $got -ne $code ]]; then
    echo "FAIL: waymark-cli $* exited $got, expected $code" >&2
    cat "$tmp/last.out" "$tmp/last.err" >&2; fail=1
  fi
  if ! grep -q -- "$pattern" "$tmp/last.out" "$tmp/last.err"; then
    echo "FAIL: waymark-cli $* did not say '$pattern':" >&2
    cat "$tmp/last.out" "$tmp/last.err" >&2; fail=1
  fi
}

scenario="$data/map_aruco.json"
size=(--width 640 --height 512)
"$tool" calibrations "$scenario" 640 512 "$tmp/rig.json" "$tmp/handeye.json" || {
  echo "FAIL: map_cell_tool" >&2; exit 1; }
db="$tmp/w.db"
base=(map build --scenario "$scenario" "${size[@]}" --kind m2m --reference 10 --views 4
      --calibration "$tmp/rig.json" --handeye "$tmp/handeye.json" --db "$db"
      --workstation "cli station")
build=("${base[@]}" --grabs 3)

bad_input() {
  expect_code 2 "exactly one of --scenario" map build --db "$db"
  expect_code 2 "exactly one of --scenario" map build --scenario "$scenario" --captures "$tmp" --db "$db"
  expect_code 2 "no-such.json" "${build[@]/$scenario/$tmp/no-such.json}"
  expect_code 2 "\-\-kind: expected m2o or m2m" map build --scenario "$scenario" --kind m2x --db "$db"
  expect_code 2 "\-\-grabs: must be in \[1, 100\]" "${base[@]}" --grabs 0
  expect_code 2 "\-\-handeye: .*missing.json" map build --scenario "$scenario" "${size[@]}" --kind m2m \
    --reference 10 --calibration "$tmp/rig.json" --handeye "$tmp/missing.json" --db "$db"
  echo '{"kind": "handeye"}' > "$tmp/bad_handeye.json"
  expect_code 2 "flange_from_camera: missing" map build --scenario "$scenario" "${size[@]}" --kind m2m \
    --reference 10 --calibration "$tmp/rig.json" --handeye "$tmp/bad_handeye.json" --db "$db"
  expect_code 2 "\-\-captures: .* is not a directory" map build --captures "$tmp/none" --kind m2m \
    --reference 10 --calibration "$tmp/rig.json" --db "$db"
  expect_code 2 "\-\-handeye, --robot, --views" map build --captures "$tmp" --views 3 --db "$db"
  expect_code 2 "\-\-cad FILE is required" map build --scenario "$scenario" --kind m2o --db "$db"
  expect_code 2 "\-\-reference and --virtual-frame exclude each other" map build --scenario "$scenario" \
    --kind m2m --reference 10 --virtual-frame 11,12 --db "$db"
  expect_code 2 "\-\-type: unknown marker type 'fpx'" "${build[@]}" --type fpx
  expect_code 2 "map ID must be a positive integer" map show abc --db "$db"
  expect_code 2 "expected .map show ID." map show --db "$db"
  expect_code 2 "exactly one of --scenario" map check 1 --db "$db"
  expect_code 2 "unknown map subcommand" map frobnicate
  expect_code 2 "map needs a subcommand" map
  run "$cli" map --help
  check 'grep -q "map check ID" "$tmp/last.out"' "map --help lacks map check"
}
if [[ $mode == bad-input ]]; then
  bad_input
  exit $fail
fi

# 1. Build (live run on the simulator) and save.
run "$cli" "${build[@]}" --out "$tmp/build.json"
cat "$tmp/last.out"
check 'grep -q "^Verdict: " "$tmp/last.out"' "map build prints no verdict"
check 'grep -q "saved as map 1 of workstation .cli station." "$tmp/last.out"' "map build does not say where it saved"
check 'grep -q "\[100%\] done" "$tmp/last.err"' "progress does not reach 100 %"
check 'grep -q "\"map_id\": 1" "$tmp/build.json"' "the JSON lacks the store id"
check 'grep -q "\"relations\"" "$tmp/build.json"' "the JSON lacks the relations"
check 'grep -q "\"reference_marker\": \"aruco 10\"" "$tmp/build.json"' "the JSON lacks the reference marker"
# 2. A rebuild archives the first map; both stay in the store.
run "$cli" "${build[@]}"
check 'grep -q "saved as map 2 .*(archived map 1)" "$tmp/last.out"' "the rebuild did not archive map 1"
run "$cli" db info --db "$db" --json
check 'grep -q "\"maps\": 2" "$tmp/last.out"' "db info does not count two maps"
# 3. Show: text and JSON.
run "$cli" map show 1 --db "$db"
check 'grep -q "^map 1 .* of workstation .cli station.: M2M, .*archived" "$tmp/last.out"' "map show 1 is not the archived M2M map"
check 'grep -q "the object is marker aruco 10" "$tmp/last.out"' "map show does not name the reference marker"
check 'grep -q "^  aruco 11: marker_from_object xyz_mm" "$tmp/last.out"' "map show lacks the relation of marker 11"
check 'grep -q "^  view 0: " "$tmp/last.out"' "map show lacks the views"
run "$cli" map show 2 --db "$db" --json
check 'grep -q "\"status\": \"active\"" "$tmp/last.out"' "map show 2 --json is not active"
check 'grep -q "\"sigma_translation_mm\"" "$tmp/last.out"' "map show --json lacks the relations' sigmas"
# 4. Check: the untouched scene holds; a marker moved by 5 mm is named, exit 1.
run "$cli" map check 2 --scenario "$scenario" "${size[@]}" --calibration "$tmp/rig.json" --db "$db" --grabs 3
cat "$tmp/last.out"
check 'grep -q "^map 2: holds" "$tmp/last.out"' "map check does not say the map holds"
expect_code 1 "aruco 12: moved" map check 2 --scenario "$scenario" "${size[@]}" \
  --calibration "$tmp/rig.json" --db "$db" --grabs 3 --move-marker 12:5
cat "$tmp/last.out"
"$cli" map check 2 --scenario "$scenario" "${size[@]}" --calibration "$tmp/rig.json" --db "$db" \
  --grabs 3 --move-marker 12:5 --json >"$tmp/check.json" 2>/dev/null
check 'grep -q "\"moved\": \[\s*\"aruco 12\"" <(tr -d "\n" <"$tmp/check.json")' "map check --json does not list aruco 12 as moved"

# 5. Bad input: exit 2, the message names the option or file.
bad_input
expect_code 2 "no map 99" map show 99 --db "$db"
expect_code 2 "\-\-move-marker: expected ID:MM" map check 2 --scenario "$scenario" --move-marker 12 \
  --db "$db" --calibration "$tmp/rig.json"
expect_code 2 "no aruco marker 42" map check 2 --scenario "$scenario" --move-marker 42:1 --db "$db" \
  --calibration "$tmp/rig.json"
exit $fail
