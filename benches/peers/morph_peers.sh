#!/usr/bin/env bash
# Side-by-side timing of one morph frame (two warps + dissolve, t = 0.5) on the same inputs:
# inbetween-morph (1 and 2 threads), the numpy references beier_neely_ref.py / mesh_warp_ref.py
# and, when installed, the C peer xmorph (`morph` CLI of the Debian package xmorph).
#
# Usage: benches/peers/morph_peers.sh [PYTHON] [ANCHORS_DIR]
#   PYTHON needs numpy, pillow, scikit-image (default /work/.venv-anchors/bin/python).
# Prints CPU seconds (best of 3) and wall seconds; the VM may be shared, so CPU time is the
# fairer number.
set -euo pipefail
PY=${1:-/work/.venv-anchors/bin/python}
ANCH=${2:-/work/shared/anchors/morph}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-/tmp/target-morph}
(cd "$ROOT" && cargo build -q --release -p inbetween-morph --example morph_time)
OURS="$CARGO_TARGET_DIR/release/examples/morph_time"
$PY "$ANCH/make_inputs.py" --out "$WORK/in" --sizes 512x512,1920x1080 >/dev/null
I="$WORK/in"

cpu_best() { # command... ; prints best user+sys seconds of 3 runs
  local best=999999
  for _ in 1 2 3; do
    local t
    t=$( { /usr/bin/time -f "%U %S" "$@" >/dev/null 2>/dev/null; } 2>&1 | tail -n 1 | awk '{print $1 + $2}')
    best=$(awk -v a="$best" -v b="$t" 'BEGIN { print (b < a) ? b : a }')
  done
  echo "$best"
}

printf "%-34s %-26s %s\n" "case" "implementation" "time"
for case in "512x512 lines_face20" "1920x1080 lines_grid100" "1920x1080 lines_face20" "512x512 mesh_grid8" "1920x1080 mesh_grid8"; do
  set -- $case
  size=$1; spec=$2
  json="$I/${spec}_${size}.json"
  for th in 1 2; do
    printf "%-34s %-26s %s\n" "$spec $size" "inbetween ${th} thread(s)" "$("$OURS" "$I/A_$size.png" "$I/B_$size.png" "$json" "$th" 3)"
  done
  if [[ $spec == lines_* ]]; then
    ref=(beier_neely_ref.py)
  else
    ref=(mesh_warp_ref.py)
  fi
  printf "%-34s %-26s %s s CPU (incl. I/O)\n" "$spec $size" "${ref[0]} (numpy f64)" \
    "$(cpu_best "$PY" "$ANCH/${ref[0]}" "$I/A_$size.png" "$I/B_$size.png" "$json" --out "$WORK/ref" --quiet)"
  if [[ $spec == mesh_* ]] && command -v morph >/dev/null 2>&1; then
    # xmorph wants TGA images and its own mesh files (M2: "nx ny" then "x y label").
    $PY - "$json" "$I/A_$size.png" "$I/B_$size.png" "$WORK" <<'PYEOF'
import json, sys
from PIL import Image
spec = json.load(open(sys.argv[1]))
w = sys.argv[4]
for key, name in (("src_mesh", "src"), ("dst_mesh", "dst")):
    m = spec[key]
    with open(f"{w}/{name}.mesh", "w") as f:
        f.write(f"M2\n{len(m[0])} {len(m)}\n")
        for j in range(len(m[0])):
            for i in range(len(m)):
                f.write(f"{m[i][j][0]} {m[i][j][1]} 0\n")
Image.open(sys.argv[2]).convert("RGB").save(f"{w}/a.tga")
Image.open(sys.argv[3]).convert("RGB").save(f"{w}/b.tga")
PYEOF
    printf "%-34s %-26s %s s CPU (incl. I/O)\n" "$spec $size" "xmorph morph (C, 1 thread)" \
      "$(cpu_best morph -start "$WORK/a.tga" -finish "$WORK/b.tga" -src "$WORK/src.mesh" -dst "$WORK/dst.mesh" -out "$WORK/xm" -steps 1 -mt 0.5 -dt 0.5)"
  fi
done
