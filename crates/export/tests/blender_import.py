"""Optional check: import a .glb written by inbetween-export into Blender (bpy 4.2) and compare
what Blender sees with what was written (sample document of examples/samples.rs).

Run: /work/.venv-anchors/bin/python crates/export/tests/blender_import.py OUT_DIR/sample.glb
"""
import math
import sys

import bpy

path = sys.argv[-1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.context.scene.render.fps = 24
bpy.ops.import_scene.gltf(filepath=path)
objs = {o.name: o for o in bpy.data.objects}
print("objects:", sorted(objs))
cube = objs["cube"]
keys = [k.name for k in cube.data.shape_keys.key_blocks]
assert keys == ["Basis", "lift"], keys
scene = bpy.context.scene
fails = 0


def check(what, got, want, tol=1e-4):
    global fails
    ok = abs(got - want) <= tol
    fails += not ok
    print(f"{'ok ' if ok else 'BAD'} {what}: {got:.6f} (expected {want:.6f})")


# glTF time 0 is our start frame 1; Blender puts time 0 on its frame 0, so our frame f
# is Blender frame f - 1 at the same fps.
# Translation keys: frame 1 (0, 0, 0), 13 (1, 0.5, 0), 25 (0, 1, 0), LINEAR; weight STEP 0 / 1 / 0.25 at 1, 7, 19.
for ours, expect_x, expect_y, expect_w in [(1, 0.0, 0.0, 0.0), (13, 1.0, 0.5, 1.0), (19, 0.5, 0.75, 0.25), (25, 0.0, 1.0, 0.25)]:
    scene.frame_set(ours - 1)
    # glTF +Y up becomes Blender +Z up: glTF (x, y, z) -> Blender (x, -z, y).
    check(f"frame {ours} translation x", cube.location.x, expect_x)
    check(f"frame {ours} translation y (Blender z)", cube.location.z, expect_y)
    check(f"frame {ours} weight 'lift'", cube.data.shape_keys.key_blocks["lift"].value, expect_w)
print("camera:", objs["camera"].type, math.degrees(objs["camera"].data.angle_y))
print("blender import:", "PASS" if fails == 0 else f"FAIL ({fails})")
sys.exit(1 if fails else 0)
