#!/usr/bin/env bash
# External checks of inbetween-export's outputs (optional; CI does not need them):
#   1. every .glb from the `samples` example passes the Khronos glTF-Validator with
#      0 errors and 0 warnings (shared/anchors/eco/validate_gltf.sh --strict);
#   2. the .usda point cache opens in usd-core (PyPI), has its time samples, interpolates
#      linearly between them and passes all UsdValidation validators;
#   3. when a Python with bpy is available ($BPY_PYTHON, default /work/.venv-anchors/bin/python),
#      sample.glb imports into Blender with the shape key, the translation and the weights
#      at sampled frames (blender_import.py).
#
# Usage: crates/export/tests/validate.sh [OUT_DIR]
# Needs: node + npm (installs gltf-validator@2.0.0-dev.3.10 into $SCRATCH/eco-npm once),
#        python3 with venv (installs usd-core into $SCRATCH/usd-venv once; skipped with
#        SKIP_USD=1). SCRATCH defaults to ${TMPDIR:-/tmp}/inbetween-validate.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../../.." && pwd)"
out="${1:-${TMPDIR:-/tmp}/inbetween-export-samples}"
scratch="${SCRATCH:-${TMPDIR:-/tmp}/inbetween-validate}"
anchors="${ANCHORS:-$root/../shared/anchors/eco}"
[ -x "$anchors/validate_gltf.sh" ] || anchors="/work/shared/anchors/eco"
mkdir -p "$out" "$scratch"

(cd "$root" && cargo run -q -p inbetween-export --example samples -- "$out")

if [ ! -d "$scratch/eco-npm/node_modules/gltf-validator" ]; then
  npm install --prefix "$scratch/eco-npm" gltf-validator@2.0.0-dev.3.10 >/dev/null
fi
export GLTF_VALIDATOR_MODULES="$scratch/eco-npm/node_modules"
fail=0
for f in "$out"/*.glb; do
  "$anchors/validate_gltf.sh" --strict "$f" | tail -n 1 || fail=1
done

if [ "${SKIP_USD:-0}" != 1 ]; then
  if [ ! -x "$scratch/usd-venv/bin/python" ]; then
    python3 -m venv "$scratch/usd-venv"
    "$scratch/usd-venv/bin/pip" install -q usd-core
  fi
  "$scratch/usd-venv/bin/python" - "$out/cache.usda" <<'PY' || fail=1
import sys
from pxr import Usd, UsdGeom, UsdValidation
stage = Usd.Stage.Open(sys.argv[1])
pts = UsdGeom.Mesh(stage.GetPrimAtPath("/Root/cube")).GetPointsAttr()
samples = pts.GetTimeSamples()
assert samples == [1.0, 2.0, 3.0, 4.0], samples
assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (1.0, 4.0)
# Vertex 6 is (0.5, 0.5, 0.5) scaled in y by 1 + 0.1 f: 0.6 at frame 2, 0.65 at 3.
y2, y25 = pts.Get(2)[6][1], pts.Get(2.5)[6][1]
assert abs(y2 - 0.6) < 1e-6 and abs(y25 - 0.625) < 1e-6, (y2, y25)
validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
errors = UsdValidation.ValidationContext(validators).Validate(stage)
for e in errors:
    print("USD:", e.GetMessage())
print(f"usd-core: {sys.argv[1]}: {'PASS' if not errors else 'FAIL'} "
      f"(samples={len(samples)} validators={len(validators)} errors={len(errors)})")
sys.exit(1 if errors else 0)
PY
fi
bpy_python="${BPY_PYTHON:-/work/.venv-anchors/bin/python}"
if [ -x "$bpy_python" ] && "$bpy_python" -c "import bpy" >/dev/null 2>&1; then
  "$bpy_python" "$here/blender_import.py" "$out/sample.glb" 2>&1 | tail -n 1 || fail=1
else
  echo "blender import: skipped (no Python with bpy; set BPY_PYTHON)"
fi
exit $fail
