"""Imports a GLB made by `inbetween render --format gltf` into Blender (bpy 4.2) and compares
each object's local transform at every frame with `inbetween eval`'s channels (issue 5,
optional; not part of CI).

    python blender_import_check.py --glb scene.glb --eval eval.json --fps 24 --start 1 [--order xyz]

Blender's importer turns glTF's Y-up into Z-up (x, y, z) -> (x, -z, y) and keys glTF time t at
Blender frame t * fps (its scene fps is set to ours first). Probe points p' = T·R·S·p are
compared after mapping Blender's result back to Y-up. Exit 0 when every object is within --tol.
"""
import argparse, json, math, sys

import bpy
from mathutils import Matrix, Quaternion, Vector

ap = argparse.ArgumentParser()
ap.add_argument("--glb", required=True)
ap.add_argument("--eval", required=True)
ap.add_argument("--fps", type=float, default=24)
ap.add_argument("--start", type=float, default=1)
ap.add_argument("--order", default="xyz")
ap.add_argument("--tol", type=float, default=1e-4)
a = ap.parse_args()

ev = json.load(open(a.eval))
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = int(round(a.fps))
scene.render.fps_base = scene.render.fps / a.fps
bpy.ops.import_scene.gltf(filepath=a.glb)

# Z-up (Blender) -> Y-up (glTF): (x, y, z) -> (x, z, -y).
to_y = Matrix(((1, 0, 0, 0), (0, 0, 1, 0), (0, -1, 0, 0), (0, 0, 0, 1)))
from_y = to_y.inverted()

def axis_q(axis, deg):
    v = Vector((1 if axis == "x" else 0, 1 if axis == "y" else 0, 1 if axis == "z" else 0))
    return Quaternion(v, math.radians(deg))

channels = ev["channels"]


def want_local(name, k):
    v = lambda c, d: channels.get(f"{name}.{c}", [d] * len(ev["frames"]))[k]
    q = Quaternion()
    for ax in a.order:
        q = axis_q(ax, v("r" + ax, 0)) @ q
    return (Matrix.Translation(Vector((v("tx", 0), v("ty", 0), v("tz", 0))))
            @ q.to_matrix().to_4x4()
            @ Matrix.Diagonal(Vector((v("sx", 1), v("sy", 1), v("sz", 1), 1))))


def want_world(obj, k):
    m = want_local(obj.name, k)
    return m if obj.parent is None else want_world(obj.parent, k) @ m

objects = sorted({k.split(".")[0] for k in channels})
frames = ev["frames"]
code = 0
for name in objects:
    obj = bpy.data.objects.get(name)
    if obj is None:
        print(f"{name}: MISSING in Blender after import")
        code = 1
        continue
    worst = 0.0
    for k, f in enumerate(frames):
        bf = f - a.start  # glTF time (f - start) / fps, keyed at Blender frame time * fps
        scene.frame_set(int(math.floor(bf)), subframe=bf - math.floor(bf))
        # World matrices on both sides (the importer may re-express a child's local frame):
        # ours from the channels through the hierarchy, Blender's mapped back to Y-up.
        want = want_world(obj, k)
        have = to_y @ obj.matrix_world @ from_y
        for p in [Vector((0, 0, 0)), Vector((1, 0, 0)), Vector((0, 1, 0)), Vector((0, 0, 1))]:
            w = want @ p
            h = have @ p
            worst = max(worst, max(abs(w[i] - h[i]) / max(1.0, abs(w[i])) for i in range(3)))
    ok = worst <= a.tol
    code |= 0 if ok else 1
    print(f"{name}: {len(frames)} frames, worst relative difference {worst:.2e} {'PASS' if ok else 'FAIL'}")
sys.exit(code)
