#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Smoke run of `waymark-cli experiment object-accuracy --quick` (quarter resolution, a few grabs):
# the report's structure and that every number is finite. The values are not asserted (too few
# grabs to mean anything); the full run measures them.
set -euo pipefail
cli="$1"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
"$cli" experiment object-accuracy --quick --out "$tmp/r.json" > "$tmp/r.md" 2> "$tmp/r.err" || {
  cat "$tmp/r.err"; exit 1; }
for section in "Static repeatability (Tables 11-13)" "Distances between the plate positions" \
    "Random placements in a plane (Figures 83-90)" "True errors and outlier flags" \
    "Erroneous detections (5.4.4)" "Baseline: LINE-2D" "Scenes without the part"; do
  grep -qF "$section" "$tmp/r.md" || { echo "missing section: $section"; exit 1; }
done
python3 - "$tmp/r.json" <<'PY'
import json, math, sys
r = json.load(open(sys.argv[1]))
def fail(msg):
    print("object-accuracy report: " + msg); sys.exit(1)
# nlohmann::json writes NaN and infinities as null: every null is a non-finite number.
def walk(node, path):
    if node is None: fail(path + " is null (a non-finite number)")
    if isinstance(node, float) and not math.isfinite(node): fail(path + " is not finite")
    if isinstance(node, dict):
        for k, v in node.items(): walk(v, path + "." + k)
    if isinstance(node, list):
        for i, v in enumerate(node): walk(v, "%s[%d]" % (path, i))
walk(r, "report")
methods = r["methods"]
if methods != ["sbm", "sbm-sot", "sbm-ect", "joint"]: fail("methods: %s" % methods)
for key in ["calibration", "shape_model", "plate_positions", "rows", "error_cases", "baseline",
            "clutter", "seconds"]:
    if key not in r: fail("missing " + key)
if len(r["plate_positions"]) != 4: fail("4 plate positions expected")
if len(r["rows"]) != 2 * len(methods): fail("estimated and true-rig rows expected per method")
for row in r["rows"]:
    for key in ["static", "distances", "placements"]:
        if key not in row: fail("row %s: missing %s" % (row.get("method"), key))
    if len(row["static"]["tol_rep_xyz_mm_abg_deg"]) != 6: fail("tol_rep needs 6 components")
    if len(row["distances"]["pairs"]) != 6: fail("6 distance pairs expected")
    if len(row["placements"]["plane_tol_z_mm_a_b_deg"]) != 3: fail("plane tol needs Z, a, b")
    for part in ["static", "placements"]:
        t = row[part]["truth"]
        for key in ["mean_mm", "max_mm", "mean_deg", "flagged", "true_outliers",
                    "missed_true_outliers", "good_flagged"]:
            if key not in t: fail("truth: missing " + key)
    if row["method"] != "joint" and "true rig" not in row["rig"] and "thesis" not in row:
        fail("row %s: thesis reference missing" % row["method"])
if len(r["error_cases"]) != 4 * len(methods): fail("4 error cases per method expected")
names = sorted({c["case"] for c in r["error_cases"]})
if names != sorted(["reference", "focal_length_-0.1mm", "poor_illumination", "shadowed_chamfer"]):
    fail("error cases: %s" % names)
b = r["baseline"]
if b["templates"] <= 0 or b["images"] <= 0: fail("baseline ran no template or image")
if len(b["ours_same_images"]) != len(methods): fail("ours beside the baseline per method")
c = r["clutter"]
if c["scenes"] != 3 or sorted(c["scenes_with_detection"]) != sorted(methods):
    fail("clutter: %s" % c)
PY
echo "object-accuracy quick report: structure ok, numbers finite"
