#!/usr/bin/env python3
"""Side-by-side timing of the deformers against Blender 4.2 and PyGeM's FFD, in one run, on the
same 1M-vertex UV sphere (999,698 vertices; box [-1.1, 1.1]^3, random control-point
displacements of amplitude 0.05, as in research/deform.md §f).

Usage (from the repository root, with the anchors' Python that has bpy and numpy):
  /work/.venv-anchors/bin/python benches/peers/deform_peers.py [--verts 1000000] [--repeat 5]
         [--skip-blender] [--skip-pygem] [--skip-ours] [--anchors DIR]

What is timed (file I/O and scene setup excluded everywhere):
  * Blender: the evaluated modifier's own execution_time (anchors/deform/blender_lattice.py and
    blender_simpledeform.py, --repeat re-evaluations, median), all CPUs the process may use.
  * PyGeM: PyGeM 2.0's FFD algorithm (its loop over control points, numpy operations on all
    points per control point, float64, one thread) re-implemented operation for operation
    (`pygem_like_ffd`), because PyGeM is not on PyPI (the `pygem` there is another project);
    its output is checked against the anchors' ref_formulas.bernstein_ffd (PyGeM-exact to
    5e-9). If `pygem` is importable it is timed instead.
  * Ours: `cargo bench -p inbetween-benches --bench deform` (criterion, 2 threads); the medians
    are read from target/criterion/deform_1M_2threads/*/new/estimates.json. They time `apply`
    of a mesh bound once (bind once, apply per frame); the binding itself (the rest copy, and
    per-vertex work that does not depend on the posed lattice, e.g. the Bernstein local
    coordinates) is timed by `benches/examples/deform_perf.rs` (`*_bind`).
Prints one table and writes it as JSON to benches/peers/deform_peers.json.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def run_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.strip().splitlines()
    return json.loads(out[-1])


def pygem_like_ffd(pts, spec):
    """PyGeM 2.0's FFD.__call__, operation for operation (float64, numpy, one thread): the
    affine map to the unit cube fitted by least squares on the box corners, the inside mask,
    one 1-D Bernstein array per axis and index (np.power twice and a binomial each), then for
    every (j, k) the product B_j(y) B_k(z) and for every i one product with B_i(x) and three
    scaled accumulations (x, y, z displacements, each a 1-D array), the map back and the masked
    copy. An earlier version accumulated into an (n, 3) array through w[:, None] * mu, which is
    about 1.9x slower than PyGeM's own sequence and overstated the ratio."""
    from scipy.special import binom

    def fit_affine(src, dst):
        a = np.hstack([src, np.ones((src.shape[0], 1))])
        x = np.linalg.lstsq(a, dst, rcond=None)[0]
        return lambda p: p @ x[:3] + x[3]

    size = np.asarray(spec.size, dtype=float)
    origin = np.asarray(spec.origin, dtype=float)
    frame = np.vstack([np.zeros((1, 3)), (spec.R @ np.diag(size)).T])
    unit = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    loc = fit_affine(frame, unit)(pts - origin)
    inside = np.all(np.logical_and(loc >= 0.0, loc <= 1.0), axis=1)
    q = loc[inside]
    n = q.shape[0]
    nx, ny, nz = spec.res

    def bernstein(col, m):
        b = np.zeros((m, n))
        for i in range(m):
            b[i, :] = binom(m - 1, i) * np.multiply(np.power(1 - q[:, col], m - 1 - i), np.power(q[:, col], i))
        return b

    bx, by, bz = bernstein(0, nx), bernstein(1, ny), bernstein(2, nz)
    mu = spec.mu
    sx = sy = sz = 0.0
    for j in range(ny):
        for k in range(nz):
            byz = np.multiply(by[j, :], bz[k, :])
            for i in range(nx):
                w = np.multiply(bx[i, :], byz)
                sx += w * mu[i, j, k, 0]
                sy += w * mu[i, j, k, 1]
                sz += w * mu[i, j, k, 2]
    shift = np.zeros((3, n))
    shift[0, :] += sx
    shift[1, :] += sy
    shift[2, :] += sz
    moved = fit_affine(unit, frame)(shift.T + q) + origin
    out = pts.copy()
    out[inside] = moved
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--verts", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--anchors", default=os.environ.get("DEFORM_ANCHORS", "/work/shared/anchors/deform"))
    ap.add_argument("--skip-blender", action="store_true")
    ap.add_argument("--skip-pygem", action="store_true")
    ap.add_argument("--skip-ours", action="store_true")
    a = ap.parse_args()
    sys.path.insert(0, a.anchors)
    from latspec import LatticeSpec  # noqa: E402
    from objio import read_obj  # noqa: E402
    import ref_formulas  # noqa: E402

    rows = []
    with tempfile.TemporaryDirectory() as td:
        mesh = os.path.join(td, "sphere.obj")
        subprocess.run([sys.executable, os.path.join(a.anchors, "make_mesh.py"), "--type", "uvsphere",
                        "--verts", str(a.verts), "--out", mesh], check=True, capture_output=True)
        verts = read_obj(mesh)[0]
        specs = {}
        for name, res, interp in [("bspline_3", 3, "bspline"), ("bspline_8", 8, "bspline"),
                                  ("linear_8", 8, "linear"), ("catmull_rom_8", 8, "catmull_rom"),
                                  ("cardinal_3", 3, "cardinal"), ("bspline_64x8x8", [64, 8, 8], "bspline")]:
            sp = {"origin": [-1.1] * 3, "size": [2.2] * 3, "resolution": res if isinstance(res, list) else [res] * 3,
                  "interpolation": interp, "random": {"seed": 42, "amplitude": 0.05}}
            path = os.path.join(td, name + ".json")
            with open(path, "w") as fh:
                json.dump(sp, fh)
            specs[name] = path
        if not a.skip_blender:
            for name, path in specs.items():
                try:
                    r = run_json([sys.executable, os.path.join(a.anchors, "blender_lattice.py"), "--mesh", mesh,
                                  "--spec", path, "--no-write", "--repeat", str(a.repeat)])
                except subprocess.CalledProcessError as e:
                    print(f"blender {name} failed: {e.stderr[-300:]}", file=sys.stderr)
                    continue
                rows.append({"case": f"ffd_{name}", "peer": "blender_4.2", "ms": r["modifier_time_s"] * 1e3,
                             "ms_min": r["modifier_time_min_s"] * 1e3})
            for mode, arg in [("twist", ["--angle", "180"]), ("bend", ["--angle", "86"]),
                              ("taper", ["--factor", "0.5"])]:
                r = run_json([sys.executable, os.path.join(a.anchors, "blender_simpledeform.py"), "--mesh", mesh,
                              "--mode", mode, *arg, "--axis", "Z", "--no-write", "--repeat", str(a.repeat)])
                rows.append({"case": f"simple_deform_{mode}", "peer": "blender_4.2", "ms": r["modifier_time_s"] * 1e3,
                             "ms_min": r["modifier_time_min_s"] * 1e3})
        if not a.skip_pygem:
            for res in (3, 8):
                path = os.path.join(td, f"bern{res}.json")
                with open(path, "w") as fh:
                    json.dump({"origin": [-1.1] * 3, "size": [2.2] * 3, "resolution": [res] * 3,
                               "random": {"seed": 42, "amplitude": 0.05}}, fh)
                spec = LatticeSpec.load(path, verts)
                try:
                    sys.path.insert(0, a.anchors)
                    from pygem_ffd import make_ffd  # noqa: E402
                    import pygem  # noqa: F401,E402
                    ffd = make_ffd(spec)
                    fn, label = (lambda: ffd(verts)), "pygem_2.0"
                except ImportError:
                    fn, label = (lambda: pygem_like_ffd(verts, spec)), "pygem_2.0_ops_numpy"
                times = []
                out = None
                for _ in range(max(1, min(a.repeat, 3))):
                    t0 = time.perf_counter()
                    out = fn()
                    times.append(time.perf_counter() - t0)
                err = float(np.abs(out - ref_formulas.bernstein_ffd(verts, spec)).max())
                rows.append({"case": f"ffd_bernstein_{res}", "peer": label, "ms": float(np.median(times)) * 1e3,
                             "ms_min": min(times) * 1e3, "max_err_vs_ref": err})
    if not a.skip_ours:
        env = dict(os.environ)
        subprocess.run(["cargo", "bench", "-p", "inbetween-benches", "--bench", "deform", "--",
                        "--warm-up-time", "1", "--measurement-time", "3"], cwd=ROOT, check=True, env=env)
        target = env.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
        base = os.path.join(target, "criterion", "deform_1M_2threads")
        for case in sorted(os.listdir(base)):
            est = os.path.join(base, case, "new", "estimates.json")
            if os.path.exists(est):
                with open(est) as fh:
                    e = json.load(fh)
                rows.append({"case": case, "peer": "inbetween (2 threads)", "ms": e["median"]["point_estimate"] / 1e6})
    print(f"{'case':28} {'peer':26} {'median ms':>10} {'min ms':>10}")
    for r in rows:
        print(f"{r['case']:28} {r['peer']:26} {r['ms']:10.2f} {r.get('ms_min', float('nan')):10.2f}")
    ours = {r["case"]: r["ms"] for r in rows if r["peer"].startswith("inbetween")}
    ratios = [{"case": r["case"], "peer": r["peer"], "peer_over_ours": r["ms"] / ours[r["case"]]}
              for r in rows if not r["peer"].startswith("inbetween") and r["case"] in ours]
    print(f"\n{'case':28} {'peer':26} {'peer / ours (medians)':>22}")
    for q in ratios:
        print(f"{q['case']:28} {q['peer']:26} {q['peer_over_ours']:22.1f}")
    with open(os.path.join(ROOT, "benches", "peers", "deform_peers.json"), "w") as fh:
        json.dump({"load_average": os.getloadavg(), "rows": rows, "ratios": ratios}, fh, indent=1)


if __name__ == "__main__":
    main()
