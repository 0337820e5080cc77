#!/usr/bin/env bash
# report.html in a real browser (headless Chromium): a small generated run's report shows the summary
# (tissues with colours, the quality checks with their marks, the total time), at least four plots with
# data, a legend on every picture, no table cell holding raw JSON, the stages in the order they ran, and
# no page wider than the window at 1280 px and at 390 px (a phone). `hewmesh report DIR` rebuilds the
# same page, and rebuilds an earlier run's report (no "tissues", no totals.stages) from what it holds.
# Keeps the screenshots (report_1280.png, report_390.png) in the work dir. Skips (77) without chromium.
set -euo pipefail
source "$(dirname "$0")/lib.sh"
chromium=${HEWMESH_CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}
[[ -n $chromium ]] || { echo "SKIPPED: needs headless Chromium (Debian package chromium; tools/install-deps.sh installs it)"; exit 77; }
"$py" -c 'import nibabel, numpy, jsonschema' 2>/dev/null || { echo "SKIPPED: needs python3-nibabel, python3-numpy, python3-jsonschema"; exit 77; }

# browser OUT-OPTION URL WIDTH HEIGHT: one headless Chromium run with a fresh profile, nothing fetched.
browser() {
  local profile; profile=$(mktemp -d "$work/profile.XXXX")
  timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking \
      --disable-component-update --disable-sync --hide-scrollbars --user-data-dir="$profile" \
      --window-size="$3,$4" --virtual-time-budget=5000 "$1" "$2" 2>> browser.log
  rm -rf "$profile"
}

# Three nested tissues (bright core, mid shell, dark shell) with noise, 28^3 voxels of 1.5 mm: four
# classes with the background, so the tissues get the brain T1 names.
"$py" - <<'PY'
import numpy as np, nibabel as nib
n = 28; z, y, x = np.mgrid[0:n, 0:n, 0:n]
r = np.sqrt((x - 13.5) ** 2 + (y - 13.5) ** 2 + (z - 13.5) ** 2)
img = np.where(r < 6, 150.0, np.where(r < 9, 100.0, np.where(r < 12, 50.0, 0.0)))
img += np.random.default_rng(1).normal(0, 4, img.shape) * (r < 12)
aff = np.diag([1.5, 1.5, 1.5, 1.0]); aff[:3, 3] = [-20, -20, -20]
nib.save(nib.Nifti1Image(img.astype(np.float32).transpose(2, 1, 0), aff), "phantom.nii.gz")
PY
"$hewmesh" run phantom.nii.gz -o out --mesh-step 1 --steps 5 2> run.log || { cat run.log; exit 1; }
"$py" -c "import json, sys, jsonschema; jsonschema.validate(json.load(open('out/report.json')), json.load(open(sys.argv[1])))" \
    "$src/tools/schema/run_report.schema.json"

# measure DIR WIDTH: the probe's findings on DIR/report.html in a frame of that width, in probe_WIDTH.json.
measure() {
  { sed 's|</body></html>||' "$1/report.html"; echo "<script>"; cat "$src/tests/cli/report_probe.js"; echo "</script></body></html>"; } > "$1/probe.html"
  cat > "$1/frame_$2.html" <<HTML
<!doctype html><html><body style="margin:0"><iframe src="probe.html" width="$2" height="900" style="border:0;display:block"></iframe>
<script>addEventListener('message', e => { const p = document.createElement('pre'); p.id = 'probe'; p.textContent = e.data; document.body.appendChild(p); });</script>
</body></html>
HTML
  browser --dump-dom "file://$work/$1/frame_$2.html" $(($2 + 40)) 960 > "$1/dom_$2.html"
  "$py" - "$1/dom_$2.html" > "$1/probe_$2.json" <<'PY'
import html, re, sys
m = re.search(r'<pre id="probe">(.*?)</pre>', open(sys.argv[1], encoding="utf-8").read(), re.S)
if not m: sys.exit("the probe wrote nothing (the page's scripts did not run)")
print(html.unescape(m.group(1)))
PY
}
measure out 1280
measure out 390
browser --screenshot="$work/report_1280.png" "file://$work/out/report.html" 1280 900 > /dev/null
browser --screenshot="$work/report_390.png" "file://$work/out/report.html" 390 844 > /dev/null

"$py" - out <<'PY'
import json, re, sys
d = sys.argv[1]
report = json.load(open(f"{d}/report.json"))
run_order = [s["name"] for s in report["totals"]["stages"]]
assert run_order[:3] == ["load", "segment", "mesh_grid"] and run_order[-1] == "pictures", run_order
assert run_order != sorted(run_order), run_order
for width in (1280, 390):
    p = json.load(open(f"{d}/probe_{width}.json"))
    where = f"at {width} px"
    assert p["width"] == width, (where, p["width"])
    assert p["scroll_width"] <= p["width"] and p["body_scroll_width"] <= p["width"], (where, p["scroll_width"], p["wide"])
    assert p["details"] >= len(run_order) and p["open_scroll_width"] <= p["width"], (where, p["open_scroll_width"], p["wide"])
    assert not p["card_overflow"], (where, p["card_overflow"])
    assert p["summary"], where
    assert re.search(r"→ [\d\u202f]+ tets and [\d\u202f]+ hexes in [\d.]+\u00a0s$", p["lede"]), (where, p["lede"])
    names = [t["name"].split()[0] for t in p["tissues"]]
    assert names == ["background", "CSF", "GM", "WM"], (where, p["tissues"])
    assert all(t["swatch"] for t in p["tissues"]), (where, p["tissues"])
    measures = [c["measure"] for c in p["checks"]]
    assert {"min dihedral", "max dihedral", "min Joe–Liu", "min scaled Jacobian", "volume deviation"} <= set(measures), measures
    assert all(c["mark"] in ("✓ pass", "✗ short") and c["cls"] in ("pass", "short") for c in p["checks"]), p["checks"]
    assert p["total"].endswith("in all") and p["time_chart_bars"] == len(run_order), (where, p["total"], p["time_chart_bars"])
    with_data = [q for q in p["plots"] if q["points"] > 0 and q["shapes"] > 0 and q["width"] > 100]
    assert len(with_data) >= 4, (where, p["plots"])
    labels = " ".join(q["label"] for q in with_data)
    for what in ("energy", "changed", "dihedral", "Joe–Liu", "scaled Jacobian", "volume deviation"):
        assert what in labels, (where, what, labels)
    assert not p["json_cells"], (where, p["json_cells"])
    assert p["stages"] == run_order, (where, p["stages"], run_order)
    assert p["pictures"] and len(p["pictures"]) == len(report["pictures"]), (where, p["pictures"])
    for pic in p["pictures"]:
        assert pic["src"], pic
        assert pic["swatches"] >= 3 or pic["scale_ticks"] >= 5, ("a picture without its legend", pic)
print("report.html:", len(with_data), "plots,", len(p["pictures"]), "pictures, stages", " ".join(run_order))
PY
for f in report_1280.png report_390.png; do
  [[ $(head -c 8 "$f" | od -An -tx1 | tr -d ' \n') == 89504e470d0a1a0a && $(stat -c %s "$f") -gt 20000 ]] || { echo "no screenshot $f"; exit 1; }
done

# hewmesh report DIR rebuilds the same page from report.json.
cp out/report.html first.html && rm out/report.html
"$hewmesh" report out 2> rebuild.log || { cat rebuild.log; exit 1; }
cmp -s first.html out/report.html || { echo "hewmesh report DIR did not rebuild the same report.html"; exit 1; }

# An earlier run's report (no tissues, totals.stages, changed_history or dihedral histograms) still gives
# the tissues from the class sizes and the stages in the documented order.
mkdir -p old && cp out/*.png old/
"$py" - <<'PY'
import json
r = json.load(open("out/report.json"))
r.pop("tissues")
r["totals"].pop("stages"); r["stages"]["segment"].pop("changed_history")
for s in ("mesh_tet", "final_tet"):
    for k in ("dihedral_min_histogram", "dihedral_max_histogram"): r["stages"][s].pop(k, None)
json.dump(r, open("old/report.json", "w"))
PY
"$hewmesh" report old 2> old.log || { cat old.log; exit 1; }
measure old 1280
"$py" - <<'PY'
import json
r, p = json.load(open("out/report.json")), json.load(open("old/probe_1280.json"))
assert p["stages"] == [s["name"] for s in r["totals"]["stages"]], p["stages"]
assert [t["name"].split()[0] for t in p["tissues"]] == ["background", "CSF", "GM", "WM"], p["tissues"]
assert not p["json_cells"] and p["scroll_width"] <= p["width"], p
PY

# A folder without report.json: one line naming it, exit 2.
set +e
"$hewmesh" report nowhere 2> missing.log
rc=$?
set -e
[[ $rc -eq 2 ]] && grep -q "nowhere/report.json" missing.log || { echo "expected exit 2 naming report.json, got $rc"; cat missing.log; exit 1; }
echo "report html test passed; screenshots in $work"
