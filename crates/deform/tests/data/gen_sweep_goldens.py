#!/usr/bin/env python3
"""Goldens for the failures found by tools/deform_sweep.py (needs /work/.venv-anchors):

  /work/.venv-anchors/bin/python crates/deform/tests/data/gen_sweep_goldens.py

  * pygem_face_points_rot: a rotated box with 120 points placed on its faces as numpy computes
    them (origin + (q * size) @ R.T, one coordinate of q exactly 0 or 1) and every boundary control
    point moved; ref_formulas.bernstein_ffd (PyGeM-exact) moves a face point only when its
    to_local01 lands in the closed cube (half of them land a few ulp outside). Mesh faces_rot.obj
    (points only, 17 digits).
  * lat_random_numpy_rng: latspec's "random" field kept as is (numpy default_rng), Blender 4.2.
  * lat_fit_negative_padding: "fit": {"padding": -0.2}, a box smaller than the mesh, Blender 4.2.
  * pull_*_connected_rand: Blender's connected proportional editing on a jittered, rotated mesh
    from tools/deform_sweep.py's random_mesh (meshes rand_sphere.obj, rand_cyl.obj), where the
    fast-marching distance we used before was 0.02-1.3 off.
  * pull_*_connected_{sphere,cyl}_1k, pull_sharp_connected_rand_sphere,
    pull_inverse_square_connected_rand_cyl: connected pulls that depend on Blender's element order
    (src/connected.rs), two of the meshes with 1000-1150 faces (meshes rand_sphere_1k.obj,
    rand_cyl_1k.obj), where Blender splits its edge table by its CPU count (2 here).
    golden_threads/*_t4, *_t8: two of them from a Blender whose CPU count is faked to 4 and 8
    (an LD_PRELOAD shim of sysconf, compiled with cc), checked by tests/it/connected.rs.
    Only these can be regenerated alone: python gen_sweep_goldens.py connected
  * pull_root_edge_rand: a root falloff on a jittered grid (meshes/rand_grid.obj, a case of
    tools/deform_sweep.py --seed 7, copied), where vertices just inside the radius amplify the
    f32 round-off of Blender's distance: float64 factors were 1.3e-6 off, f32 ones are not.
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import gen_goldens as gg  # noqa: E402
from gen_goldens import ANCH, PY, mesh_path, ref_formulas, write  # noqa: E402
from latspec import LatticeSpec  # noqa: E402
from objio import read_obj  # noqa: E402


def faces_rot():
    spec = {"origin": [-0.7, 0.2, -0.4], "size": [1.3, 0.9, 1.7], "rotation_deg": [33.0, -71.0, 128.0],
            "resolution": [3, 4, 3], "units": "normalized", "displacements": []}
    rng = np.random.default_rng(7)
    for i in range(3):
        for j in range(4):
            for k in range(3):
                if i in (0, 2) or j in (0, 3) or k in (0, 2):
                    spec["displacements"].append(
                        {"index": [i, j, k], "delta": [float("%.4g" % x) for x in rng.uniform(-0.2, 0.2, 3)]})
    ls = LatticeSpec(spec)
    q = rng.random((120, 3))
    q[np.arange(120), np.arange(120) % 3] = (np.arange(120) // 3) % 2
    pts = ls.origin + (q * ls.size) @ ls.R.T
    with open(mesh_path("faces_rot"), "w") as fh:
        fh.write("# points on the faces of a rotated box (gen_sweep_goldens.py)\n")
        for p in pts:
            fh.write("v %s %s %s\n" % tuple(repr(float(x)) for x in p))
    v = read_obj(mesh_path("faces_rot"))[0]
    assert (v == pts).all()
    loc = ls.to_local01(v)
    outside = int((~np.all((loc >= 0) & (loc <= 1), axis=1)).sum())
    print("face points a few ulp outside:", outside, "of", len(v))
    out = ref_formulas.bernstein_ffd(v, ls)
    write("pygem_face_points_rot", "pygem.ffd", "faces_rot", spec, out, digits=17)


def blender_as_is(name, mesh, spec):
    """blender_lattice.py on the spec as written (no expansion of "random")."""
    with tempfile.TemporaryDirectory() as td:
        sp, op = os.path.join(td, "s.json"), os.path.join(td, "o.obj")
        with open(sp, "w") as fh:
            json.dump(spec, fh)
        subprocess.run([PY, os.path.join(ANCH, "blender_lattice.py"), "--mesh", mesh_path(mesh), "--spec", sp,
                        "--out", op, "--repeat", "1"], check=True, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        out = read_obj(op)[0]
    v = read_obj(mesh_path(mesh))[0]
    err = float(np.abs(ref_formulas.blender_lattice(v, LatticeSpec(spec, v)) - out).max())
    assert err < 1e-5, (name, err)
    write(name, "blender.lattice", mesh, spec, out)


def connected_cases():
    sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
    from deform_sweep import random_mesh
    from objio import write_obj

    for name, seed, lo, hi in (("rand_sphere", 11, 150, 400), ("rand_cyl", 3, 300, 600)):
        rng = np.random.default_rng(seed)
        while True:
            kind, verts, fidx, foff = random_mesh(rng, lo, hi)
            if kind == {"rand_sphere": "uvsphere", "rand_cyl": "cylinder"}[name]:
                break
        write_obj(mesh_path(name), verts, fidx, foff, header="gen_sweep_goldens.py random_mesh seed %d" % seed)
    v = read_obj(mesh_path("rand_sphere"))[0]
    ext = float((v.max(0) - v.min(0)).max())
    gg.run_prop("pull_constant_connected_rand", "rand_sphere",
                {"seeds": [5, 40], "move": [0.1 * ext, -0.2 * ext, 0.15 * ext], "radius": 0.6 * ext,
                 "falloff": "constant", "metric": "geodesic"})
    v = read_obj(mesh_path("rand_cyl"))[0]
    ext = float((v.max(0) - v.min(0)).max())
    gg.run_prop("pull_smooth_connected_rand", "rand_cyl",
                {"seeds": [200], "move": [0.0, 0.3 * ext, -0.1 * ext], "radius": 0.45 * ext,
                 "falloff": "smooth", "metric": "geodesic"})


def connected_order_cases():
    """Connected pulls that depend on Blender's element order (src/connected.rs): two meshes of
    1000-1150 faces, where Blender 4.2 splits its edge table in two (2 CPUs, as on the machine that
    made these), and the small meshes above. The previous propagation (faces of an edge in
    ascending order, one edge table, queueing after along-edge steps next to a seed, float64)
    misses each of them by more than 1e-6."""
    sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
    from deform_sweep import random_mesh
    from objio import write_obj

    for name, kind, seed in (("rand_sphere_1k", "uvsphere", 5), ("rand_cyl_1k", "cylinder", 8)):
        rng = np.random.default_rng(seed)
        while True:
            k, verts, fidx, foff = random_mesh(rng, 950, 1200)
            if k == kind and 1000 <= len(foff) - 1 <= 1150:
                break
        write_obj(mesh_path(name), verts, fidx, foff, header="gen_sweep_goldens.py random_mesh seed %d" % seed)
    cases = (
        ("pull_smooth_connected_sphere_1k", "rand_sphere_1k", {"seeds": [17, 600], "falloff": "smooth"}, 0.7,
         [0.2, -0.1, 0.15]),
        ("pull_root_connected_sphere_1k", "rand_sphere_1k", {"seeds": [248, 396], "falloff": "root"}, 0.5,
         [-0.1, 0.25, 0.05]),
        ("pull_linear_connected_cyl_1k", "rand_cyl_1k", {"seeds": [280, 434], "falloff": "linear"}, 0.8,
         [0.05, 0.1, -0.3]),
        ("pull_sphere_connected_cyl_1k", "rand_cyl_1k", {"seeds": [300, 900, 1001], "falloff": "sphere"}, 0.45,
         [0.3, 0.0, 0.1]),
        ("pull_sharp_connected_rand_sphere", "rand_sphere", {"seeds": [10, 273], "falloff": "sharp"}, 0.75,
         [0.1, 0.1, 0.2]),
        ("pull_inverse_square_connected_rand_cyl", "rand_cyl", {"seeds": [10, 313], "falloff": "inverse_square"},
         0.6, [-0.2, 0.1, 0.1]),
    )
    for name, mesh, p, r, mv in cases:
        v = read_obj(mesh_path(mesh))[0]
        lo, hi = v.min(0), v.max(0)
        ext = float((hi - lo).max())
        p = dict(p, move=[float("%.6g" % (m * ext)) for m in mv], radius=float("%.6g" % (r * ext)),
                 metric="geodesic")
        gg.run_prop(name, mesh, p)


FAKE_NPROC_C = r"""
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdlib.h>
#include <unistd.h>
static long fake(void) { const char *s = getenv("FAKE_NPROC"); return s ? atol(s) : 0; }
long sysconf(int name) {
  static long (*real)(int);
  if (!real) real = (long (*)(int))dlsym(RTLD_NEXT, "sysconf");
  if ((name == _SC_NPROCESSORS_ONLN || name == _SC_NPROCESSORS_CONF) && fake() > 0) return fake();
  return real(name);
}
"""


def connected_threads_cases():
    """golden_threads/: Blender 4.2 with a faked CPU count (an LD_PRELOAD sysconf shim, built with cc),
    where its edge table is split in 4 or 8 (tests/it/connected.rs, connected_distances_for_threads)."""
    import shutil

    out_dir = os.path.join(HERE, "golden_threads")
    os.makedirs(out_dir, exist_ok=True)
    cases = (("pull_sphere_connected_cyl_1k_t8", "rand_cyl_1k", 8, {"seeds": [649], "falloff": "sphere"},
              0.6, [0.3, 0.0, 0.1]),
             ("pull_smooth_connected_sphere_1k_t4", "rand_sphere_1k", 4, {"seeds": [88, 436], "falloff": "smooth"},
              0.6, [-0.1, 0.25, 0.05]))
    with tempfile.TemporaryDirectory() as td:
        c, so = os.path.join(td, "fake_nproc.c"), os.path.join(td, "fake_nproc.so")
        with open(c, "w") as fh:
            fh.write(FAKE_NPROC_C)
        subprocess.run([shutil.which("cc") or "gcc", "-shared", "-fPIC", "-O2", "-o", so, c, "-ldl"], check=True)
        for name, mesh, threads, p, r, mv in cases:
            v = read_obj(mesh_path(mesh))[0]
            ext = float((v.max(0) - v.min(0)).max())
            p = dict(p, move=[float("%.6g" % (m * ext)) for m in mv], radius=float("%.6g" % (r * ext)),
                     metric="geodesic", type="pull")
            op = os.path.join(td, "o.obj")
            env = dict(os.environ, LD_PRELOAD=so, FAKE_NPROC=str(threads))
            args = ["--move", *map(str, p["move"]), "--radius", str(p["radius"]), "--falloff", p["falloff"].upper(),
                    "--seed-index", *map(str, p["seeds"]), "--connected"]
            subprocess.run([PY, os.path.join(ANCH, "blender_proportional.py"), "--mesh", mesh_path(mesh), "--out", op,
                            *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
            out = read_obj(op)[0]
            rec = {"name": name, "anchor": "blender.proportional", "blender_threads": threads, "mesh": mesh,
                   "params": p, "expected": [float(f"{x:.9g}") for x in gg.flat(out)]}
            with open(os.path.join(out_dir, name + ".json"), "w") as fh:
                json.dump(rec, fh, separators=(",", ":"))
            print(name, threads, len(out))


def root_edge_case():
    gg.run_prop("pull_root_edge_rand", "rand_grid",
                {"seeds": [84, 110, 190], "move": [0.017274312048869, 1.221640688518767, 2.0883541906240364],
                 "radius": 1.1865490669492809, "falloff": "root", "metric": "euclidean"})


def main():
    gg.make_meshes()
    root_edge_case()
    connected_cases()
    connected_order_cases()
    connected_threads_cases()
    faces_rot()
    blender_as_is("lat_random_numpy_rng", "sphere_off",
                  {"resolution": [4, 3, 5], "rotation_deg": [12.0, -40.0, 75.0], "interpolation": "catmull_rom",
                   "random": {"seed": 4242, "amplitude": 0.15}})
    blender_as_is("lat_fit_negative_padding", "cyl",
                  {"resolution": [3, 3, 4], "fit": {"padding": -0.2}, "interpolation": ["bspline", "linear", "cardinal"],
                   "units": "world", "displacements": [{"index": [-1, 1, 2], "delta": [0.2, -0.1, 0.3]},
                                                       {"index": [0, 0, 0], "delta": [-0.15, 0.1, 0.0]}]})


if __name__ == "__main__":
    if sys.argv[1:] == ["connected"]:
        connected_order_cases()
        connected_threads_cases()
    else:
        main()
