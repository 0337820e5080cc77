#!/bin/bash
# hewmesh segment / evaluate / stability on a generated raw volume: outputs, report keys, and bad input
# refused with one line and exit code 2.
set -u
source "$(dirname "$0")/lib.sh"
$PY - <<'PY' || fail "python could not write the test volumes"
import struct, random
random.seed(3)
n = 24
def write(name, f):
    with open(name, "wb") as out:
        for z in range(n):
            for y in range(n):
                for x in range(n):
                    out.write(struct.pack("<f", f(x, y, z)))
def cls(x, y, z):
    r = ((x - 11.5) ** 2 + (y - 11.5) ** 2 + (z - 11.5) ** 2) ** 0.5
    return 3 if r < 5 else 2 if r < 8 else 1 if r < 10 else 0
write("img.raw", lambda x, y, z: 0.0 if cls(x, y, z) == 0 else 30.0 * cls(x, y, z) + random.gauss(0, 3))
write("flat.raw", lambda x, y, z: 7.0)
write("nan.raw", lambda x, y, z: float("nan") if (x, y, z) == (3, 4, 5) else float(x))
write("truth.raw", lambda x, y, z: float(cls(x, y, z)))
write("empty.raw", lambda x, y, z: 0.0)
PY
RAW="--dims 24,24,24 --type float32"
"$BIN" --device cpu segment img.raw $RAW -o seg.nii.gz --report r.json 2> log.txt || { cat log.txt; fail "segment failed"; }
[ -s seg.nii.gz ] || fail "no output written"
grep -q "iteration" log.txt || fail "no per-iteration progress on stderr"
for k in method classes lambda omega seed iterations energy_history centroids merged_segments seconds \
         seconds_per_iteration kernel_seconds device; do
  grep -q "\"$k\"" r.json || fail "report lacks key $k"
done
# Device policy: --device auto on a CPU-type Vulkan device (lavapipe) segments on the CPU reference (faster
# there); --device gpu keeps it on the Vulkan device. Skipped when no Vulkan device is found.
if "$BIN" info --json 2>/dev/null | $PY -c "import json,sys; j=json.load(sys.stdin); c=j.get('chosen'); sys.exit(0 if any(d.get('name')==c and d.get('type')=='cpu' for d in j.get('devices',[])) else 1)"; then
  "$BIN" segment img.raw $RAW -o auto.nii.gz --report auto.json -q || fail "segment (auto) failed"
  "$BIN" --device gpu segment img.raw $RAW -o gpu.nii.gz --report gpu.json -q || fail "segment (gpu) failed"
  $PY -c "import json,sys; a=json.load(open('auto.json'))['device']; g=json.load(open('gpu.json'))['device']; sys.exit(0 if a=='cpu-reference' and g!='cpu-reference' else 1)" \
    || fail "device policy: auto should segment on the CPU reference and gpu on the Vulkan device on lavapipe"
else
  echo "SKIP device policy: no CPU-type Vulkan device selected"
fi
"$BIN" evaluate seg.nii.gz --truth truth.raw $RAW --json > ev.json 2> ev.err || { cat ev.err; fail "evaluate failed"; }
$PY -c "import json,sys; j=json.load(open('ev.json')); sys.exit(0 if j['sa'] > 99 and len(j['dice']) == 4 else 1)" \
  || { cat ev.json; fail "evaluate: SA should exceed 99% on an easy phantom"; }
"$BIN" --device cpu stability img.raw $RAW --runs 3 --json > st.json 2> st.err || { cat st.err; fail "stability failed"; }
grep -q scv_percent st.json || fail "stability prints no SCV"
expect_bad() {  # args...: must exit 2 with exactly one line on stderr
  "$BIN" --device cpu "$@" > /dev/null 2> err.txt
  rc=$?
  [ $rc -eq 2 ] || { cat err.txt; fail "expected exit 2 for: $*  (got $rc)"; }
  [ "$(wc -l < err.txt)" -eq 1 ] || { cat err.txt; fail "expected one line for: $*"; }
}
expect_bad segment img.raw $RAW -o x.nii.gz --classes 1
expect_bad segment img.raw $RAW -o x.nii.gz --classes 256
expect_bad segment img.raw $RAW -o x.nii.gz --lambda -0.5
expect_bad segment img.raw $RAW -o x.nii.gz --omega 0
expect_bad segment img.raw $RAW -o x.nii.gz --omega 11
expect_bad segment flat.raw $RAW -o x.nii.gz
expect_bad segment nan.raw $RAW -o x.nii.gz
expect_bad segment img.raw $RAW -o x.nii.gz --mask empty.raw  # empty mask
expect_bad segment img.raw $RAW -o x.nii.gz --bias-degree 9
"$BIN" --device cpu segment empty.raw $RAW -o emptymask.nii.gz --bias off -q 2>/dev/null  # constant: refused
[ -e emptymask.nii.gz ] && fail "a constant image must not produce output"
# --view: the iterations live in a window under Xvfb (when the viewer is built and a Vulkan device and
# xvfb-run exist); the labels written are the same as without the window.
if [ -x "$(dirname "$BIN")/hewmesh-view" ] && command -v xvfb-run > /dev/null && "$BIN" info 2>/dev/null | grep -q chosen; then
  xvfb-run -a -s "-screen 0 1280x1024x24" "$BIN" --device cpu segment img.raw $RAW -o live.nii.gz --view --view-close \
      2> live.txt || { cat live.txt; fail "segment --view failed"; }
  cmp <(gzip -dc live.nii.gz) <(gzip -dc seg.nii.gz) > /dev/null || fail "segment --view wrote other labels"
fi
echo "PASS"
