#!/usr/bin/env python3
"""Randomised sweep of `inbetween deform` against the anchors on fresh meshes and specs.

  /work/.venv-anchors/bin/python crates/deform/tools/deform_sweep.py \
      --bin /tmp/target-h4/release/inbetween [--kinds lattice,simple,pygem,pull,connected] \
      [--cases 100] [--seed 1] [--work /tmp/deform-sweep] [--keep-failures]

Every case draws a fresh mesh (grid, UV sphere or cylinder from make_mesh.py, 150 to 3,000
vertices, random size, anisotropic scale, rotation, offset and jitter) and a fresh spec:
  lattice  Blender 4.2's Lattice modifier (blender_lattice.py's build_mesh/build_lattice, run in
           this process, one case after another): every basis (one or per axis), resolutions 1-64
           per axis mixed, rotations, `outside`, strength (also negative), fitted boxes (padding
           may be negative) and explicit boxes that do not contain the mesh, displacements in
           world or normalised units (negative indices), sometimes latspec's `random` field.
           Tolerance 1e-5 x the box's largest edge.
  simple   Blender's SimpleDeform (twist/bend/taper/stretch, every axis, limits, locks, an origin
           with rotation, negative angles and factors). Tolerance 1e-5 x the mesh's largest extent.
  pygem    ref_formulas.bernstein_ffd (PyGeM-exact, float64): degrees 1-10 per axis, rotated
           boxes, mesh points placed exactly on the box faces and outside. Tolerance 1e-9.
  pull     Blender's proportional-editing translate: every falloff, Euclidean ("connected" off)
           and connected (our geodesic metric), seed indices or seed_near. Tolerance 1e-6.
  connected  the pull cases with "connected" always on (metric "geodesic"); meshes of 150-2500
           vertices, so both sides of Blender's 1000-face switch of its edge table. Blender's
           edge order depends on its thread count from 1000 faces on: our default follows the
           CPU count of this machine, as Blender does (deform::blender_thread_count).
Prints one line per case and a summary (worst error / tolerance per kind); the exit status is 1
when a case fails. Failing inputs are kept under --work/fail_<kind>_<n>/ with a README line.
Blender runs in this process (bpy); the machine is shared, so it runs one case at a time.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np

ANCH = "/work/shared/anchors/deform"
sys.path.insert(0, ANCH)
import make_mesh  # noqa: E402
import ref_formulas  # noqa: E402
from latspec import LatticeSpec, rot_xyz_deg  # noqa: E402
from objio import read_obj, write_obj  # noqa: E402

BASES = ["linear", "cardinal", "catmull_rom", "bspline"]
FALLOFFS = ["SMOOTH", "SPHERE", "ROOT", "INVERSE_SQUARE", "SHARP", "LINEAR", "CONSTANT"]


def random_mesh(rng, lo=150, hi=3000):
    kind = rng.choice(["grid", "uvsphere", "cylinder"])
    n = int(rng.integers(lo, hi))
    verts, (fidx, foff) = {"grid": make_mesh.grid, "uvsphere": make_mesh.uvsphere,
                           "cylinder": make_mesh.cylinder}[kind](n, 2.0)
    scale = rng.uniform(0.3, 3.0) * rng.uniform(0.5, 1.5, 3)
    verts = verts * scale
    if rng.random() < 0.5:
        verts = verts + rng.normal(0, 0.01 * scale.max(), verts.shape)
    if rng.random() < 0.7:
        verts = verts @ rot_xyz_deg(rng.uniform(-180, 180, 3)).T
    verts = verts + rng.uniform(-2, 2, 3)
    # what the OBJ holds (9 digits) is what everybody reads
    verts = np.array([[float("%.9g" % x) for x in v] for v in verts])
    return str(kind), verts, fidx, foff


def random_lattice_spec(rng, verts, bernstein=False):
    if bernstein:
        res = [int(rng.integers(1, 12)) if rng.random() < 0.1 else int(rng.integers(2, 12))
               for _ in range(3)]
    else:
        choices = [1, 2, 3, 4, 5, 6, 7, 8, 11, 16, 23, 32, 64]
        while True:
            res = [int(rng.choice(choices)) for _ in range(3)]
            if np.prod(res) <= 40000:
                break
    d = {"resolution": res}
    lo, hi = verts.min(0), verts.max(0)
    ext = hi - lo
    r = rng.random()
    if r < 0.4:
        if rng.random() < 0.5:
            d["fit"] = {"padding": float(rng.choice([0.0, 0.05, 0.2, -0.1, -0.3]))}
    else:
        # an explicit box: around, inside or partly off the mesh
        c = (lo + hi) / 2 + rng.uniform(-0.6, 0.6, 3) * ext
        size = ext.max() * rng.uniform(0.3, 1.6, 3)
        if rng.random() < 0.1:
            size[int(rng.integers(0, 3))] *= -1  # a mirrored box (latspec and Blender take it)
        d["origin"] = (c - size / 2).tolist()
        d["size"] = size.tolist()
    if rng.random() < 0.6:
        d["rotation_deg"] = [float(x) for x in rng.choice([0, 90, -90, 180, 30, 45], 3)] \
            if rng.random() < 0.3 else rng.uniform(-180, 180, 3).tolist()
    if not bernstein:
        if rng.random() < 0.5:
            d["interpolation"] = str(rng.choice(BASES))
        else:
            d["interpolation"] = [str(rng.choice(BASES)) for _ in range(3)]
        if rng.random() < 0.25:
            d["outside"] = True
        if rng.random() < 0.4:
            d["strength"] = float(rng.choice([0.5, -1.0, 1.7, 0.0, rng.uniform(-2, 2)]))
    units = "world" if rng.random() < 0.5 else "normalized"
    d["units"] = units
    npts = int(np.prod(res))
    if rng.random() < 0.25:
        d["random"] = {"seed": int(rng.integers(0, 2**31)), "amplitude": float(rng.uniform(0.01, 0.2))}
    k = int(min(npts, rng.integers(1, 40)))
    disp = []
    for _ in range(k):
        idx = [int(rng.integers(-n, n)) for n in res]
        amp = rng.uniform(0.02, 0.3)
        delta = rng.uniform(-amp, amp, 3)
        if units == "world":
            delta = delta * ext.max()
        disp.append({"index": idx, "delta": delta.tolist()})
    d["displacements"] = disp
    return d


def run_cli(args, binp, mesh_path, spec, out_path, spec_path):
    with open(spec_path, "w") as fh:
        json.dump(spec, fh)
    r = subprocess.run([binp, "deform", mesh_path, "--spec", spec_path, "-o", out_path, "-q"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        return None, r.stderr.strip()
    return read_obj(out_path)[0], None


class Blender:
    def __init__(self):
        import bpy  # noqa: F401

        self.bpy = bpy
        sys.path.insert(0, ANCH)
        import blender_lattice as bl

        self.bl = bl

    def reset(self):
        self.bpy.ops.wm.read_factory_settings(use_empty=True)

    def lattice(self, verts, fidx, foff, spec):
        bpy = self.bpy
        self.reset()
        ob = self.bl.build_mesh(bpy, verts, fidx, foff)
        lob = self.bl.build_lattice(bpy, spec)
        mod = ob.modifiers.new("Lattice", "LATTICE")
        mod.object = lob
        mod.strength = spec.strength
        dg = bpy.context.evaluated_depsgraph_get()
        dg.update()
        return self.bl.positions(ob.evaluated_get(dg)).astype(np.float64)

    def simple(self, verts, fidx, foff, p):
        bpy = self.bpy
        self.reset()
        ob = self.bl.build_mesh(bpy, verts, fidx, foff)
        mod = ob.modifiers.new("SimpleDeform", "SIMPLE_DEFORM")
        mod.deform_method = p["mode"].upper()
        mod.deform_axis = p["axis"]
        if p["mode"] in ("twist", "bend"):
            mod.angle = math.radians(p["angle"])
        else:
            mod.factor = p["factor"]
        mod.limits = p["limits"]
        mod.lock_x, mod.lock_y, mod.lock_z = ("X" in p["lock"]), ("Y" in p["lock"]), ("Z" in p["lock"])
        if "origin" in p:
            emp = bpy.data.objects.new("origin", None)
            bpy.context.scene.collection.objects.link(emp)
            emp.location = p["origin"]["location"]
            emp.rotation_euler = [math.radians(x) for x in p["origin"]["rotation_deg"]]
            mod.origin = emp
        dg = bpy.context.evaluated_depsgraph_get()
        dg.update()
        return self.bl.positions(ob.evaluated_get(dg)).astype(np.float64)

    def pull(self, verts, fidx, foff, seeds, move, radius, falloff, connected):
        bpy = self.bpy
        self.reset()
        ob = self.bl.build_mesh(bpy, verts, fidx, foff)
        bpy.context.view_layer.objects.active = ob
        ob.select_set(True)
        me = ob.data
        me.vertices.foreach_set("select", np.zeros(len(me.vertices), bool))
        me.edges.foreach_set("select", np.zeros(len(me.edges), bool))
        me.polygons.foreach_set("select", np.zeros(len(me.polygons), bool))
        for s in seeds:
            me.vertices[s].select = True
        bpy.ops.object.mode_set(mode="EDIT")
        bpy.ops.transform.translate(value=tuple(move), use_proportional_edit=True,
                                    proportional_edit_falloff=falloff, proportional_size=radius,
                                    use_proportional_connected=connected)
        bpy.ops.object.mode_set(mode="OBJECT")
        buf = np.empty(len(me.vertices) * 3, dtype=np.float32)
        me.vertices.foreach_get("co", buf)
        return buf.reshape(-1, 3).astype(np.float64)


def case_lattice(rng, blender):
    kind, verts, fidx, foff = random_mesh(rng)
    spec = random_lattice_spec(rng, verts)
    ls = LatticeSpec(spec, verts)
    expected = blender.lattice(verts, fidx, foff, ls)
    stage = dict(spec, type="lattice")
    tol = 1e-5 * float(np.max(np.abs(ls.size)))
    ref = ref_formulas.blender_lattice(verts, ls)
    return kind, verts, fidx, foff, {"stages": [stage]}, expected, tol, dict(ls.describe(), _ref=ref)


def case_pygem(rng, blender):
    kind, verts, fidx, foff = random_mesh(rng, 150, 2000)
    spec = random_lattice_spec(rng, verts, bernstein=True)
    ls = LatticeSpec(spec, verts)
    # the box is fixed before vertices move (a fit would follow them)
    spec.pop("fit", None)
    spec["origin"], spec["size"] = ls.origin.tolist(), ls.size.tolist()
    ls = LatticeSpec(spec, verts)
    # put some vertices exactly on the box faces (as numpy computes them) and some outside
    n = len(verts)
    pick = rng.choice(n, size=min(n, int(rng.integers(10, 80))), replace=False)
    q = rng.random((len(pick), 3))
    ax = rng.integers(0, 3, len(pick))
    q[np.arange(len(pick)), ax] = rng.choice([0.0, 1.0], len(pick))
    far = rng.random(len(pick)) < 0.2
    q[far] = rng.uniform(-0.5, 1.5, (int(far.sum()), 3))
    verts = verts.copy()
    verts[pick] = ls.origin + (q * ls.size) @ ls.R.T
    expected = ref_formulas.bernstein_ffd(verts, ls)
    stage = dict(spec, type="lattice", basis="bernstein")
    return kind, verts, fidx, foff, {"stages": [stage]}, expected, 1e-9, ls.describe()


def case_simple(rng, blender):
    kind, verts, fidx, foff = random_mesh(rng)
    mode = str(rng.choice(["twist", "bend", "taper", "stretch"]))
    p = {"mode": mode, "axis": str(rng.choice(["X", "Y", "Z"]))}
    if mode in ("twist", "bend"):
        p["angle"] = float(rng.choice([rng.uniform(-720, 720), rng.uniform(-90, 90), 0.0, 360.0]))
    else:
        p["factor"] = float(rng.choice([rng.uniform(-3, 3), rng.uniform(-0.5, 0.5), 0.0]))
    a, b = sorted(rng.uniform(0, 1, 2))
    p["limits"] = [0.0, 1.0] if rng.random() < 0.3 else ([float(b), float(a)] if rng.random() < 0.1
                                                         else [float(a), float(b)])
    p["lock"] = [str(x) for x in rng.choice(["X", "Y", "Z"], int(rng.integers(0, 3)), replace=False)]
    if rng.random() < 0.5:
        p["origin"] = {"location": (verts.mean(0) + rng.uniform(-1, 1, 3)).tolist(),
                       "rotation_deg": (rng.uniform(-180, 180, 3) if rng.random() < 0.7
                                        else np.zeros(3)).tolist()}
    expected = blender.simple(verts, fidx, foff, p)
    stage = dict(p, type="simple_deform")
    tol = 1e-5 * float((verts.max(0) - verts.min(0)).max())
    # ref_formulas' float64 SimpleDeform: tells f32 noise of Blender from our errors
    org = None
    if "origin" in p:
        org = np.eye(4)
        org[:3, :3] = ref_formulas.euler_xyz(p["origin"]["rotation_deg"])
        org[:3, 3] = p["origin"]["location"]
    amt = math.radians(p["angle"]) if mode in ("twist", "bend") else p["factor"]
    ref = ref_formulas.simpledeform(verts, mode, amt, "XYZ".index(p["axis"]), p["limits"],
                                    ["XYZ".index(c) for c in p["lock"]], org)
    return kind, verts, fidx, foff, {"stages": [stage]}, expected, tol, dict(p, _ref=ref)


def case_pull(rng, blender, connected=None):
    kind, verts, fidx, foff = random_mesh(rng, 150, 2500)
    ext = float((verts.max(0) - verts.min(0)).max())
    falloff = str(rng.choice(FALLOFFS))
    draw = bool(rng.random() < 0.4)
    connected = draw if connected is None else connected
    radius = float(ext * rng.uniform(0.05, 0.8))
    move = (rng.uniform(-0.5, 0.5, 3) * ext).tolist()
    stage = {"type": "pull", "move": move, "radius": radius, "falloff": falloff.lower(),
             "metric": "geodesic" if connected else "euclidean"}
    if rng.random() < 0.3:
        near = (verts.mean(0) + rng.uniform(-1, 1, 3) * ext / 2)
        seeds = [int(np.argmin(np.linalg.norm(verts - near, axis=1)))]
        stage["seed_near"] = near.tolist()
    else:
        seeds = sorted({int(x) for x in rng.integers(0, len(verts), int(rng.integers(1, 4)))})
        stage["seeds"] = seeds
    expected = blender.pull(verts, fidx, foff, seeds, move, radius, falloff, connected)
    desc = dict(stage)
    if not connected:
        # the documented falloff in float64 (blender_proportional.py's formulas)
        d = np.min(np.linalg.norm(verts[:, None, :] - verts[seeds][None, :, :], axis=2), axis=1)
        y = np.clip(1 - d / radius, 0, 1)
        w = {"SMOOTH": 3 * y * y - 2 * y ** 3, "SPHERE": np.sqrt(2 * y - y * y), "ROOT": np.sqrt(y),
             "INVERSE_SQUARE": y * (2 - y), "SHARP": y * y, "LINEAR": y, "CONSTANT": np.ones_like(y)}[falloff]
        w = np.where(d < radius, w, 0.0)
        desc["_ref"] = verts + w[:, None] * np.asarray(move)
    return kind, verts, fidx, foff, {"stages": [stage]}, expected, 1e-6, desc


def case_connected(rng, blender):
    return case_pull(rng, blender, connected=True)


KINDS = {"lattice": case_lattice, "simple": case_simple, "pygem": case_pygem, "pull": case_pull,
         "connected": case_connected}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--kinds", default="lattice,simple,pygem,pull")
    ap.add_argument("--cases", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--work", default="/tmp/deform-sweep")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    kinds = a.kinds.split(",")
    blender = Blender() if any(k in ("lattice", "simple", "pull", "connected") for k in kinds) else None
    summary = {}
    f32_limited = {}
    failed = 0
    for kind in kinds:
        rng = np.random.default_rng([a.seed, list(KINDS).index(kind)])
        worst = (0.0, None)
        nfail = 0
        for n in range(a.cases):
            mk, verts, fidx, foff, spec, expected, tol, desc = KINDS[kind](rng, blender)
            d = os.path.join(a.work, "cur")
            os.makedirs(d, exist_ok=True)
            mp, op, sp = (os.path.join(d, x) for x in ("in.obj", "out.obj", "spec.json"))
            write_obj(mp, verts, fidx, foff)
            # the OBJ writer keeps 9 digits: reread what we wrote (PyGeM's points keep 17)
            if kind == "pygem":
                with open(mp, "w") as fh:
                    for v in verts:
                        fh.write("v %s %s %s\n" % tuple(repr(float(x)) for x in v))
                    for f in range(len(foff) - 1):
                        fh.write("f " + " ".join(str(i + 1) for i in fidx[foff[f]:foff[f + 1]]) + "\n")
            got, err = run_cli(a, a.bin, mp, spec, op, sp)
            if got is None:
                e, msg = math.inf, err
            else:
                e, msg = float(np.abs(got - expected).max()), ""
            ratio = e / tol
            ok = ratio <= 1.0
            note = ""
            ref = desc.pop("_ref", None) if isinstance(desc, dict) else None
            if ref is not None and got is not None:
                ref_ratio = float(np.abs(ref - expected).max()) / tol
                ours_ref = float(np.abs(got - ref).max()) / tol
                note = "ref_formulas(f64)-anchor %.3g, ours-ref_formulas %.3g" % (ref_ratio, ours_ref)
                if not ok and ours_ref <= 1e-3 and ref_ratio > 1.0:
                    note += " [anchor f32 limit: the f64 formula misses it as much]"
                    f32_limited[kind] = f32_limited.get(kind, 0) + 1
                msg = msg or note
            if ratio > worst[0]:
                worst = (ratio, n)
            if not ok:
                nfail += 1
                keep = os.path.join(a.work, "fail_%s_%d" % (kind, n))
                shutil.rmtree(keep, ignore_errors=True)
                shutil.copytree(d, keep)
                np.save(os.path.join(keep, "expected.npy"), expected)
                with open(os.path.join(keep, "README"), "w") as fh:
                    fh.write(json.dumps({"kind": kind, "mesh": mk, "err": e, "tol": tol,
                                         "desc": desc, "cli_error": msg}, default=str) + "\n")
            if not a.quiet or not ok:
                print("%-8s %4d %-8s n=%5d f=%5d err/tol %.3g %s %s" % (
                    kind, n, mk, len(verts), len(foff) - 1, ratio, "ok" if ok else "FAIL", msg[:200]),
                    flush=True)
        summary[kind] = {"cases": a.cases, "failures": nfail, "worst_err_over_tol": worst[0],
                         "worst_case": worst[1], "failures_at_the_anchors_f32_limit": f32_limited.get(kind, 0)}
        failed += nfail
    print(json.dumps(summary, indent=1))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
