#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Contract of `waymark-cli calibrate handeye ... --db PATH [--activate]` at 640 x 512: a simulated
# hand-eye capture calibrated with the stereo calibration estimated from a simulated stereo
# capture, the result checked against the ground truth, saved into the store and shown by
# `db info`; bad input exits 2 with a message naming the file and field.
#   calibrate_handeye_contract.sh CLI CHECKER DATA_DIR
set -u
cli="$1"
checker="$2"
data="$3"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() { if ! eval "$1"; then echo "FAIL: $2" >&2; fail=1; fi; }
run() {  # run a command that must succeed, showing its output on failure
  if ! "$@" >"$tmp/last.out" 2>"$tmp/last.err"; then
    echo "FAIL: $* exited $?" >&2; cat "$tmp/last.out" "$tmp/last.err" >&2; fail=1; return 1
  fi
}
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

# 1. The stereo calibration, estimated from a simulated stereo capture.
run "$cli" sim capture --scenario "$data/capture_circle.json" --out "$tmp/stereo" --kind stereo \
  --views 10 --width 640 --height 512
run "$cli" calibrate stereo --images "$tmp/stereo" --plate "$tmp/stereo/plate.json" \
  --out "$tmp/calib.json"

# 2. The hand-eye, saved into a new store and made active.
run "$cli" sim capture --scenario "$data/capture_circle.json" --out "$tmp/handeye" --kind handeye \
  --views 6 --width 640 --height 512
run "$cli" calibrate handeye --images "$tmp/handeye" --plate "$tmp/handeye/plate.json" \
  --stereo "$tmp/calib.json" --out "$tmp/handeye.json" --db "$tmp/w.db" --activate \
  --robot UR10-TEST-1
cat "$tmp/last.out"
check 'grep -q "Chain error (Eq. 87)" "$tmp/last.out"' "hand-eye report lacks the chain error"
check 'grep -q "^Verdict: " "$tmp/last.out"' "hand-eye report lacks the verdict"
check 'grep -q "saved into $tmp/w.db as hand-eye calibration 1 of robot UR10-TEST-1" "$tmp/last.out"' \
  "the report does not say where the calibration was saved"
check 'grep -q "(active)" "$tmp/last.out"' "the saved calibration is not reported active"
check 'grep -q "\[100%\] done" "$tmp/last.err"' "progress does not reach 100 %"
check 'grep -q "\"verdict_detail\"" "$tmp/handeye.json"' "the JSON lacks the verdict with its reasons"
check 'grep -q "\"rule\": \"handeye.good_poses\"" "$tmp/handeye.json"' "the verdict lacks its rules"
check 'grep -q "\"hand_eye_calibration_id\": 1" "$tmp/handeye.json"' "the JSON lacks the store id"
# Perfect robot: X inherits the estimated stereo calibration's error and the detection noise
# over 6 poses (as calibrate_contract.sh): bound 0.5 mm / 0.15 deg.
"$checker" handeye "$tmp/handeye.json" "$tmp/handeye/ground_truth.json" 0.5 0.15 || {
  echo "FAIL: hand-eye is not close to the ground truth" >&2; fail=1; }
run "$cli" db info --db "$tmp/w.db"
cat "$tmp/last.out"
check 'grep -q "calibrations: *0 stereo, 1 hand-eye" "$tmp/last.out"' "db info does not show the hand-eye record"
check '[[ $(ls "$tmp/w.db.images" | wc -l) -ge 6 ]]' "the six left images are not in the store"
# A second calibration for the same robot and rig joins the history (not active).
run "$cli" calibrate handeye --images "$tmp/handeye" --plate "$tmp/handeye/plate.json" \
  --stereo "$tmp/calib.json" --out "$tmp/handeye2.json" --db "$tmp/w.db" --robot UR10-TEST-1
check 'grep -q "hand-eye calibration 2 .*(not active" "$tmp/last.out"' "the second save is not reported inactive"
run "$cli" db info --db "$tmp/w.db" --json
check 'grep -q "\"hand_eye_calibrations\": 2" "$tmp/last.out"' "db info --json does not count two hand-eye records"
# Without --db nothing is saved, the JSON is still written.
run "$cli" calibrate handeye --images "$tmp/handeye" --plate "$tmp/handeye/plate.json" \
  --stereo "$tmp/calib.json" --out "$tmp/handeye3.json"
check '[[ -s "$tmp/handeye3.json" ]]' "calibrate handeye without --db did not write its JSON"
run "$cli" calibrate handeye --help
check 'grep -q -- "--activate" "$tmp/last.out"' "calibrate handeye --help does not list --activate"

# 3. Bad input.
expect_bad "need --db PATH" calibrate handeye --images "$tmp/handeye" --plate "$tmp/handeye/plate.json" \
  --stereo "$tmp/calib.json" --out "$tmp/x.json" --activate
# A capture without robot poses: a hand-eye manifest whose first view lost its pose.
cp -r "$tmp/handeye" "$tmp/nopose"
python3 - "$tmp/nopose/capture.json" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
del m["views"][0]["base_from_flange"]
json.dump(m, open(sys.argv[1], "w"), indent=2)
PY
expect_bad "views\[0\].base_from_flange: missing" calibrate handeye --images "$tmp/nopose" \
  --plate "$tmp/handeye/plate.json" --stereo "$tmp/calib.json" --out "$tmp/x.json"
# A stereo calibration of another image size: refused before detecting, naming both sizes.
python3 - "$tmp/calib.json" "$tmp/calib_big.json" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
def scale(node):
    if isinstance(node, dict):
        for k, v in node.items():
            if k in ("width", "width_px"): node[k] = 2 * v
            elif k in ("height", "height_px"): node[k] = 2 * v
            else: scale(v)
    elif isinstance(node, list):
        for v in node: scale(v)
scale(c)
json.dump(c, open(sys.argv[2], "w"), indent=2)
PY
expect_bad "image is 640 x 512, but the stereo calibration is for 1280 x 1024" calibrate handeye \
  --images "$tmp/handeye" --plate "$tmp/handeye/plate.json" --stereo "$tmp/calib_big.json" \
  --out "$tmp/x.json"
check '[[ ! -e "$tmp/x.json" ]]' "a refused calibration wrote its output file"
exit $fail
