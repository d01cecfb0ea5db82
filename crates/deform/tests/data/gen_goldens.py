#!/usr/bin/env python3
"""Regenerate the deform goldens from the anchor harnesses (needs /work/.venv-anchors).

  /work/.venv-anchors/bin/python crates/deform/tests/data/gen_goldens.py [--only NAME_SUBSTR]

Every golden is one JSON file in golden/: {"name", "anchor", "mesh", "params", "expected"},
"expected" being the deformed vertex positions, flat [x0, y0, z0, x1, ...], in input order.
  * anchor "blender.lattice": anchors/deform/blender_lattice.py (bpy 4.2, f32), params = the
    lattice spec in latspec.py's schema (random fields are expanded to explicit normalized
    displacements first, so the spec is reproducible without numpy's generator).
  * anchor "pygem.ffd": PyGeM's FFD as reproduced by anchors/deform/ref_formulas.py
    (bernstein_ffd, float64, verified against PyGeM 2.0 to 5e-9), written with 17 digits.
  * anchor "blender.simple_deform": anchors/deform/blender_simpledeform.py.
  * anchor "blender.proportional": anchors/deform/blender_proportional.py.
Meshes come from anchors/deform/make_mesh.py and live in meshes/.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ANCH = "/work/shared/anchors/deform"
sys.path.insert(0, ANCH)
from latspec import LatticeSpec  # noqa: E402
from objio import read_obj  # noqa: E402
import ref_formulas  # noqa: E402

PY = sys.executable
MESHES = {
    "sphere": ["--type", "uvsphere", "--verts", "320", "--size", "2"],
    "cyl": ["--type", "cylinder", "--verts", "330", "--size", "2"],
    "grid": ["--type", "grid", "--verts", "400", "--size", "2"],
    "sphere_off": ["--type", "uvsphere", "--verts", "260", "--size", "1.6", "--center", "0.3", "-0.2", "0.5"],
}


def mesh_path(name):
    return os.path.join(HERE, "meshes", name + ".obj")


def make_meshes():
    for name, args in MESHES.items():
        p = mesh_path(name)
        if not os.path.exists(p):
            subprocess.run([PY, os.path.join(ANCH, "make_mesh.py"), *args, "--out", p], check=True,
                           stdout=subprocess.DEVNULL)


def expand_random(spec):
    """Turn "random" into explicit normalized displacements (merging explicit ones)."""
    spec = dict(spec)
    verts = read_obj(mesh_path(spec.pop("_mesh")))[0] if "_mesh" in spec else None
    if "random" not in spec:
        return spec
    ls = LatticeSpec(spec, verts)
    mu = ls.mu
    nu, nv, nw = ls.res
    disp = []
    for i in range(nu):
        for j in range(nv):
            for k in range(nw):
                if np.any(mu[i, j, k] != 0):
                    disp.append({"index": [i, j, k], "delta": [float(f"{x:.4g}") for x in mu[i, j, k]]})
    spec.pop("random")
    spec["units"] = "normalized"
    spec["displacements"] = disp
    return spec


def flat(v):
    return [float(x) for x in np.asarray(v, dtype=np.float64).ravel()]


def write(name, anchor, mesh, params, out, digits=9):
    rec = {"name": name, "anchor": anchor, "mesh": mesh, "params": params,
           "expected": [float(f"{x:.{digits}g}") for x in flat(out)]}
    with open(os.path.join(HERE, "golden", name + ".json"), "w") as fh:
        json.dump(rec, fh, separators=(",", ":"))
    print(name, anchor, len(out))


def run_blender_lattice(name, mesh, spec):
    spec = expand_random(dict(spec, _mesh=mesh))
    with tempfile.TemporaryDirectory() as td:
        sp = os.path.join(td, "s.json")
        op = os.path.join(td, "o.obj")
        with open(sp, "w") as fh:
            json.dump(spec, fh)
        subprocess.run([PY, os.path.join(ANCH, "blender_lattice.py"), "--mesh", mesh_path(mesh), "--spec", sp,
                        "--out", op, "--repeat", "1"], check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        out = read_obj(op)[0]
    # sanity: the documented formula reproduces the anchor
    v = read_obj(mesh_path(mesh))[0]
    ref = ref_formulas.blender_lattice(v, LatticeSpec(spec, v))
    err = float(np.abs(ref - out).max())
    assert err < 1e-5, (name, err)
    write(name, "blender.lattice", mesh, spec, out)


def run_pygem(name, mesh, spec):
    spec = expand_random(dict(spec, _mesh=mesh))
    v = read_obj(mesh_path(mesh))[0]
    out = ref_formulas.bernstein_ffd(v, LatticeSpec(spec, v))
    write(name, "pygem.ffd", mesh, spec, out, digits=17)


def run_simpledeform(name, mesh, p):
    args = ["--mode", p["mode"], "--axis", p.get("axis", "X"),
            "--limits", *map(str, p.get("limits", [0, 1]))]
    if "angle" in p:
        args += ["--angle", str(p["angle"])]
    else:
        args += ["--factor", str(p["factor"])]
    if p.get("lock"):
        args += ["--lock", *p["lock"]]
    if "origin" in p:
        args += ["--origin-loc", *map(str, p["origin"]["location"]),
                 "--origin-rot-deg", *map(str, p["origin"].get("rotation_deg", [0, 0, 0]))]
    with tempfile.TemporaryDirectory() as td:
        op = os.path.join(td, "o.obj")
        subprocess.run([PY, os.path.join(ANCH, "blender_simpledeform.py"), "--mesh", mesh_path(mesh),
                        "--out", op, "--repeat", "1", *args], check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        out = read_obj(op)[0]
    write(name, "blender.simple_deform", mesh, dict(p, type="simple_deform"), out)


def run_prop(name, mesh, p):
    args = ["--move", *map(str, p["move"]), "--radius", str(p["radius"]), "--falloff", p["falloff"].upper()]
    if "seeds" in p:
        args += ["--seed-index", *map(str, p["seeds"])]
    else:
        args += ["--seed-near", *map(str, p["seed_near"])]
    if p.get("metric") == "geodesic":
        args += ["--connected"]
    with tempfile.TemporaryDirectory() as td:
        op = os.path.join(td, "o.obj")
        subprocess.run([PY, os.path.join(ANCH, "blender_proportional.py"), "--mesh", mesh_path(mesh),
                        "--out", op, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        out = read_obj(op)[0]
    write(name, "blender.proportional", mesh, dict(p, type="pull"), out)


FIT = {"fit": {"padding": 0.05}}
LATTICE = [
    ("lat_bspline_3_sphere", "sphere", dict(FIT, resolution=[3, 3, 3], random={"seed": 1, "amplitude": 0.1})),
    ("lat_linear_2_sphere", "sphere", dict(FIT, resolution=[2, 2, 2], interpolation="linear",
                                           random={"seed": 2, "amplitude": 0.15})),
    ("lat_cardinal_4_sphere", "sphere", dict(FIT, resolution=[4, 4, 4], interpolation="cardinal",
                                             random={"seed": 3, "amplitude": 0.1})),
    ("lat_catmull_5_cyl", "cyl", dict(FIT, resolution=[5, 5, 5], interpolation="catmull_rom",
                                      random={"seed": 4, "amplitude": 0.08})),
    ("lat_mixed_243_sphere", "sphere", dict(FIT, resolution=[2, 4, 3],
                                            interpolation=["linear", "cardinal", "bspline"],
                                            random={"seed": 5, "amplitude": 0.1})),
    ("lat_res1_axis_cyl", "cyl", dict(FIT, resolution=[1, 3, 4], random={"seed": 6, "amplitude": 0.1})),
    ("lat_res111_sphere", "sphere", dict(FIT, resolution=[1, 1, 1],
                                         displacements=[{"index": [0, 0, 0], "delta": [0.1, -0.2, 0.3]}])),
    ("lat_linear_64_cyl", "cyl", dict(FIT, resolution=[64, 2, 3], interpolation="linear",
                                      random={"seed": 7, "amplitude": 0.02})),
    ("lat_catmull_3x3x64_cyl", "cyl", dict(FIT, resolution=[3, 3, 64], interpolation="catmull_rom",
                                           random={"seed": 8, "amplitude": 0.02})),
    ("lat_bspline_8_sphere", "sphere", dict(FIT, resolution=[8, 8, 8], random={"seed": 9, "amplitude": 0.05})),
    ("lat_bspline_rot_sphere_off", "sphere_off", dict(origin=[-0.9, -0.6, -0.7], size=[2.4, 1.5, 2.2],
                                                      rotation_deg=[20, -35, 50], resolution=[4, 3, 5],
                                                      random={"seed": 10, "amplitude": 0.1})),
    ("lat_cardinal_rot_cyl", "cyl", dict(origin=[-0.8, 0.9, -1.2], size=[1.6, 1.8, 2.4],
                                         rotation_deg=[0, 0, -90], resolution=[3, 4, 5], interpolation="cardinal",
                                         random={"seed": 11, "amplitude": 0.1})),
    ("lat_outside_bspline_4_sphere", "sphere", dict(FIT, resolution=[4, 4, 4], outside=True,
                                                    random={"seed": 12, "amplitude": 0.1})),
    ("lat_outside_linear_3_cyl", "cyl", dict(FIT, resolution=[3, 4, 3], interpolation="linear", outside=True,
                                             random={"seed": 13, "amplitude": 0.1})),
    ("lat_strength_half_catmull_3", "sphere", dict(FIT, resolution=[3, 3, 3], interpolation="catmull_rom",
                                                   strength=0.5, random={"seed": 14, "amplitude": 0.2})),
    ("lat_strength_neg_bspline_5", "cyl", dict(FIT, resolution=[5, 3, 4], strength=-0.7,
                                               random={"seed": 15, "amplitude": 0.1})),
    ("lat_partial_box_bspline", "sphere", dict(origin=[-0.5, -0.5, 0.0], size=[1.0, 1.0, 1.2],
                                               resolution=[4, 4, 4], random={"seed": 16, "amplitude": 0.15})),
    ("lat_partial_box_linear_rot", "sphere", dict(origin=[-0.2, -0.8, -0.6], size=[1.2, 1.0, 1.0],
                                                  rotation_deg=[30, 10, 0], resolution=[3, 2, 3],
                                                  interpolation="linear", random={"seed": 17, "amplitude": 0.2})),
    ("lat_world_units_corner", "sphere", dict(FIT, resolution=[3, 3, 3], units="world",
                                              displacements=[{"index": [-1, -1, -1], "delta": [0.3, 0.2, 0.4]},
                                                             {"index": [0, 1, 2], "delta": [-0.2, 0.0, 0.1]}])),
    ("lat_grid2d_burtnyk", "grid", dict(FIT, resolution=[9, 4, 1], interpolation="linear",
                                        random={"seed": 18, "amplitude": 0.05})),
    ("lat_cardinal_16_grid", "grid", dict(FIT, resolution=[16, 16, 2], interpolation="cardinal",
                                          random={"seed": 19, "amplitude": 0.02})),
    ("lat_mixed_rot_outside_strength", "sphere_off", dict(origin=[-0.6, -1.1, -0.4], size=[1.9, 2.0, 2.1],
                                                          rotation_deg=[-15, 25, 5], resolution=[5, 4, 3],
                                                          interpolation=["bspline", "catmull_rom", "linear"],
                                                          outside=True, strength=0.8,
                                                          random={"seed": 20, "amplitude": 0.1})),
]
PYGEM = [
    ("pygem_2_sphere", "sphere", dict(FIT, resolution=[2, 2, 2], random={"seed": 21, "amplitude": 0.2})),
    ("pygem_3_sphere", "sphere", dict(FIT, resolution=[3, 3, 3], random={"seed": 22, "amplitude": 0.1})),
    ("pygem_435_rot_sphere_off", "sphere_off", dict(origin=[-0.9, -0.6, -0.7], size=[2.4, 1.5, 2.2],
                                                    rotation_deg=[20, -35, 50], resolution=[4, 3, 5],
                                                    random={"seed": 23, "amplitude": 0.1})),
    ("pygem_8_cyl", "cyl", dict(FIT, resolution=[8, 8, 8], random={"seed": 24, "amplitude": 0.05})),
    ("pygem_132_cyl", "cyl", dict(FIT, resolution=[1, 3, 2], random={"seed": 25, "amplitude": 0.1})),
    ("pygem_partial_box_sphere", "sphere", dict(origin=[-0.5, -0.5, 0.0], size=[1.0, 1.0, 1.2],
                                                resolution=[3, 4, 3], random={"seed": 26, "amplitude": 0.15})),
    ("pygem_world_units_grid", "grid", dict(FIT, resolution=[6, 2, 3], units="world",
                                            displacements=[{"index": [2, 1, 1], "delta": [0.0, 0.1, 0.3]},
                                                           {"index": [-1, 0, -1], "delta": [0.2, 0.0, -0.1]}])),
    ("pygem_12_rot_cyl", "cyl", dict(origin=[-0.8, 0.9, -1.2], size=[1.6, 1.8, 2.4], rotation_deg=[0, 0, -90],
                                     resolution=[12, 3, 4], random={"seed": 27, "amplitude": 0.03})),
]
SIMPLE = [
    ("sd_twist_x_90_cyl", "cyl", dict(mode="twist", angle=90, axis="X")),
    ("sd_twist_z_180_limits", "cyl", dict(mode="twist", angle=180, axis="Z", limits=[0.2, 0.8])),
    ("sd_twist_y_lock_x", "cyl", dict(mode="twist", angle=-120, axis="Y", lock=["X"])),
    ("sd_twist_z_origin", "cyl", dict(mode="twist", angle=75, axis="Z",
                                       origin={"location": [0.3, -0.2, 0.4], "rotation_deg": [10, 20, 30]})),
    ("sd_bend_x_90", "cyl", dict(mode="bend", angle=90, axis="X")),
    ("sd_bend_y_60_limits", "cyl", dict(mode="bend", angle=60, axis="Y", limits=[0.1, 0.7])),
    ("sd_bend_z_120", "cyl", dict(mode="bend", angle=120, axis="Z")),
    ("sd_bend_z_origin_limits", "sphere", dict(mode="bend", angle=200, axis="Z", limits=[0.3, 0.9],
                                                origin={"location": [0.1, 0.2, -0.3], "rotation_deg": [0, 40, 0]})),
    ("sd_taper_z_05", "cyl", dict(mode="taper", factor=0.5, axis="Z")),
    ("sd_taper_x_lock_y", "sphere", dict(mode="taper", factor=1.2, axis="X", lock=["Y"], limits=[0.0, 0.6])),
    ("sd_stretch_y_04", "cyl", dict(mode="stretch", factor=0.4, axis="Y")),
    ("sd_stretch_z_neg_limits", "cyl", dict(mode="stretch", factor=-0.3, axis="Z", limits=[0.3, 1.0])),
    ("sd_twist_x_lock_yz_limits", "sphere_off", dict(mode="twist", angle=300, axis="X", lock=["Y", "Z"],
                                                      limits=[0.25, 0.75])),
    ("sd_taper_y_origin", "sphere_off", dict(mode="taper", factor=-0.6, axis="Y",
                                              origin={"location": [0.5, 0.5, 0.0], "rotation_deg": [0, 0, 45]})),
]
PROP = [
    (f"pull_{f}_grid", "grid", dict(seeds=[210], move=[0.0, 0.1, 0.5], radius=0.7, falloff=f, metric="euclidean"))
    for f in ["smooth", "sphere", "root", "inverse_square", "sharp", "linear", "constant"]
] + [
    ("pull_smooth_two_seeds_sphere", "sphere", dict(seeds=[5, 200], move=[0.2, 0.0, 0.3], radius=0.9,
                                                    falloff="smooth", metric="euclidean")),
    ("pull_root_near_cyl", "cyl", dict(seed_near=[0.5, 0.0, 0.0], move=[0.3, 0.0, 0.0], radius=1.0,
                                       falloff="root", metric="euclidean")),
    ("pull_linear_geodesic_cyl", "cyl", dict(seed_near=[0.5, 0.0, 0.0], move=[0.3, 0.0, 0.0], radius=1.2,
                                             falloff="linear", metric="geodesic")),
    ("pull_smooth_geodesic_sphere", "sphere", dict(seeds=[0], move=[0.0, 0.0, 0.4], radius=1.5,
                                                   falloff="smooth", metric="geodesic")),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default="")
    a = ap.parse_args()
    make_meshes()
    for name, mesh, spec in LATTICE:
        if a.only in name:
            run_blender_lattice(name, mesh, spec)
    for name, mesh, spec in PYGEM:
        if a.only in name:
            run_pygem(name, mesh, spec)
    for name, mesh, p in SIMPLE:
        if a.only in name:
            run_simpledeform(name, mesh, p)
    for name, mesh, p in PROP:
        if a.only in name:
            run_prop(name, mesh, p)


if __name__ == "__main__":
    main()
