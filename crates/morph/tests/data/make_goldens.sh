#!/usr/bin/env bash
# Regenerates the reference outputs in this folder with the anchor scripts
# (shared/anchors/morph: make_inputs.py, beier_neely_ref.py, mesh_warp_ref.py).
# Usage: make_goldens.sh PYTHON ANCHORS_DIR   (needs numpy, pillow, scikit-image)
set -euo pipefail
PY=${1:-python3}
ANCH=${2:-/work/shared/anchors/morph}
HERE=$(cd "$(dirname "$0")" && pwd)
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
cd "$TMP"
$PY "$ANCH/make_inputs.py" --out in --sizes 96x96,128x96 >/dev/null
cp in/A_96x96.png in/B_96x96.png in/C_96x96.png in/D_96x96.png in/A_128x96.png in/B_128x96.png "$HERE/"
cp in/lines_face20_96x96.json in/lines_grid100_128x96.json in/mesh_grid8_96x96.json in/mesh_face_128x96.json "$HERE/"
$PY "$HERE/make_custom.py" "$HERE"
bn() { name=$1; shift; $PY "$ANCH/beier_neely_ref.py" "$@" --out "o_$name" --quiet; }
mw() { name=$1; shift; $PY "$ANCH/mesh_warp_ref.py" "$@" --out "o_$name" --quiet; }
bn face20 "$HERE/A_96x96.png" "$HERE/B_96x96.png" "$HERE/lines_face20_96x96.json" --save-maps
bn grid100 "$HERE/A_128x96.png" "$HERE/B_128x96.png" "$HERE/lines_grid100_128x96.json" --t 0.3 --interp center --dissolve smoothstep
bn custom "$HERE/C_96x96.png" "$HERE/D_96x96.png" "$HERE/lines_custom_96x96.json" --t 0.6 --supersample 2 --border constant --bg 30,60,90 --dissolve sigmoid:6
bn perp "$HERE/A_96x96.png" "$HERE/B_96x96.png" "$HERE/lines_face20_96x96.json" --t 0.7 --perp-scale --dissolve power:2
bn dmap "$HERE/A_96x96.png" "$HERE/B_96x96.png" "$HERE/lines_face20_96x96.json" --t 0.5 --dissolve-map "$HERE/delay_96x96.png" --max-delay 0.5
# RGBA inputs (an alpha ramp; from benches/peers/morph_sweep.py): the reference reads RGB only
bn alpha "$HERE/alpha_A_28x163.png" "$HERE/alpha_B_28x163.png" "$HERE/lines_alpha_28x163.json"
bn keys "$HERE/C_96x96.png" "$HERE/D_96x96.png" "$HERE/lines_keys_96x96.json" --frames 4
mw mgrid8 "$HERE/A_96x96.png" "$HERE/B_96x96.png" "$HERE/mesh_grid8_96x96.json"
mw mface "$HERE/A_128x96.png" "$HERE/B_128x96.png" "$HERE/mesh_face_128x96.json" --filter box --t 0.4
mw mcustom "$HERE/C_96x96.png" "$HERE/D_96x96.png" "$HERE/mesh_custom_96x96.json" --t 0.65 --dissolve smoothstep
mw mkeys "$HERE/C_96x96.png" "$HERE/D_96x96.png" "$HERE/mesh_keys_96x96.json" --frames 3
for d in o_*; do
  n=${d#o_}
  for f in "$d"/*.png; do
    case "$n:$(basename "$f")" in *keys:warp*) continue ;; esac
    cp "$f" "$HERE/ref_${n}_$(basename "$f")"
  done
done
$PY - "$HERE" <<'PYEOF'
import sys, numpy as np
here = sys.argv[1]
m = np.load("o_face20/mapA_0000.npy").astype("<f4")
m.tofile(here + "/ref_face20_mapA_0000.f32")
PYEOF
echo "goldens written to $HERE"
