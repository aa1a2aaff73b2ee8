#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# `waymark-cli job run` contract at 640 x 512: bad input exits 2 with a message naming the
# option; a store without calibrations exits 2 saying what to make first; with a fixture store
# (job_store_fixture: labelled truth calibrations, maps built from projected points) a projected
# pick-place succeeds (exit 0), writes its JSON with the true TCP errors, and logs two jobs.
# Usage: job_run.sh CLI FIXTURE SCENARIO
set -u
cli="$1"
fixture="$2"
scenario="$3"
fail=0
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

expect() {
  local want="$1" pattern="$2"; shift 2
  local err
  err=$("$cli" "$@" 2>&1 >/dev/null)
  local got=$?
  if [[ $got -ne $want ]]; then
    echo "FAIL: waymark-cli $* exited $got, expected $want: $err" >&2; fail=1
  elif [[ -n "$pattern" ]] && ! grep -q -- "$pattern" <<<"$err"; then
    echo "FAIL: waymark-cli $* did not say '$pattern': $err" >&2; fail=1
  fi
}

small=(--width 640 --height 512)
expect 2 "subcommand" job
expect 2 "unknown subcommand" job walk
expect 2 "--scenario" job run --kind pick
expect 2 "--kind" job run --scenario "$scenario"
expect 2 "expected pick, place or pick-place" job run --scenario "$scenario" --kind carry
expect 2 "--observer" job run --scenario "$scenario" --kind pick --observer x-ray
expect 2 "go together" job run --scenario "$scenario" --kind pick --width 640
expect 2 "--support-points" job run --scenario "$scenario" --kind pick --support-points 1
expect 2 "--extrapolation" job run --scenario "$scenario" --kind pick --extrapolation cubic
expect 2 "no such file" job run --scenario "$dir/none.json" --kind pick
expect 2 "--no-such" job run --scenario "$scenario" --kind pick --no-such 1
echo '{"seed": "one"}' > "$dir/bad.json"
expect 2 "seed" job run --scenario "$dir/bad.json" --kind pick

# An empty store: nothing calibrated yet.
"$cli" db --db "$dir/empty.db" info > /dev/null 2>&1
expect 2 "no active stereo calibration" job run --scenario "$scenario" --kind pick \
  --db "$dir/empty.db" "${small[@]}"

# The fixture store: the normal path.
if ! "$fixture" "$dir/jobs.db" "$scenario" 640 512; then
  echo "FAIL: the fixture store was not made" >&2; exit 1
fi
expect 2 "640 x 512" job run --scenario "$scenario" --kind pick --db "$dir/jobs.db"
out=$("$cli" job run --scenario "$scenario" --kind pick-place --db "$dir/jobs.db" \
  --observer projected "${small[@]}" --out "$dir/job.json" 2>"$dir/err")
got=$?
if [[ $got -ne 0 ]]; then
  echo "FAIL: pick-place exited $got: $(cat "$dir/err")" >&2; echo "$out" >&2; fail=1
fi
for want in "true TCP error at pick" "true TCP error at place" "Verdict"; do
  grep -q "$want" <<<"$out" || { echo "FAIL: the report lacks '$want'" >&2; fail=1; }
done
grep -q '"status": "succeeded"' "$dir/job.json" || { echo "FAIL: job.json" >&2; fail=1; }
grep -q '"tcp_error_mm"' "$dir/job.json" || { echo "FAIL: job.json lacks the truth" >&2; fail=1; }
grep -q '\[100%\] done' "$dir/err" || { echo "FAIL: no final progress line" >&2; fail=1; }
jobs=$("$cli" db --db "$dir/jobs.db" info 2>/dev/null | grep -i "jobs" | head -1)
grep -q "2" <<<"$jobs" || { echo "FAIL: the store does not hold 2 jobs: $jobs" >&2; fail=1; }
echo "$out" | tail -4
exit $fail
