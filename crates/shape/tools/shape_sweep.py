#!/usr/bin/env python3
"""Randomised sweep of `inbetween shape` on freshly generated meshes.

Usage:
    python shape_sweep.py --bin PATH/inbetween [--cases N] [--seed S]
                          [--max-faces F] [--keep DIR] [--only KIND,...]
                          [--bad-input] [--quiet]

Every case draws one or two fresh closed genus-0 meshes from a seed and runs
the CLI methods that apply to them; the exact methods (matching, sphere,
recursive) are then checked with
/work/shared/anchors/shape/check_interp.py --hausdorff-tol 1e-12 --si ends.

Generators (all verified closed, oriented, vertex-manifold, genus 0, positive
area, before use; transformed by a random rotation, scale 1e-3..1e3 and
translation):
  star      noisy/spiky star-shaped blob (icosphere times a random radial
            function with a few sharp spikes);
  sheared   the same blob pushed through random shears (x, y + f(x, z), z),
            which are bijections of space: deep concavities, not star-shaped,
            never self-intersecting;
  tube      long capped tube, twisted and bent by shears (snake);
  lobes     dumbbells and multi-lobed shapes: marching cubes (scikit-image)
            of spheres joined by thin capsules, decimated (qslim);
  blob      marching cubes of a random metaball field (one component);
  boxes     CAD-like union of random integer boxes (voxel faces: many
            coplanar triangles, exact integer coordinates), sometimes left
            unrotated so coplanarity stays exact;
  fan       high-valence poles: UV sphere or capped cylinder with
            valence 64..512 fans;
  slivers   any of the above with edge splits near the ends (needles) and
            edge flips of flat quads;
  remeshed  a copy of another mesh, midpoint-upsampled, renumbered and with
            rotated face corners.

Cases:
  pair      A and B from two generators: sphere (obj, some glb), sometimes
            with landmarks (extreme vertices along shared random directions),
            remesh, recursive on small pairs;
  matching  B is A moved by a smooth deformation: matching linear; ARAP on A
            against itself rotated by 180 degrees (minimum volume ratio
            >= 0.95);
  star      two star generators: star method (ends approximated: topology
            only); a non-star mesh must be refused with the multi-hit count;
  axial     tubes: axial method (topology only, or a clean refusal naming
            the slice).

--bad-input runs malformed OBJ files, non-manifold and genus-1 meshes,
landmark file errors and impossible parameters: each must exit non-zero
without a panic, name the file or option, and leave no frame files.

Failing meshes are copied to --keep (default
/work/notes/session7/shape_cases/) with the command that failed.
"""
import argparse
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ANCHORS = "/work/shared/anchors/shape"
sys.path.insert(0, ANCHORS)
import make_meshes as mm  # noqa: E402
from check_interp import read_obj, self_intersections  # noqa: E402

CHECK = os.path.join(ANCHORS, "check_interp.py")
PY = sys.executable


# ----------------------------------------------------------------------------
# mesh helpers
# ----------------------------------------------------------------------------

def random_rotation(rng):
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def axis_rotation(axis, angle):
    axis = np.asarray(axis, float)
    axis /= np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]],
                  [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def place(V, rng, exact=False):
    """Random similarity (rotation, scale 1e-3..1e3, offset)."""
    if exact:
        return V * float(2.0 ** rng.integers(-3, 4))
    s = 10.0 ** rng.uniform(-3, 3)
    R = random_rotation(rng)
    t = rng.normal(size=3) * s * rng.uniform(0, 3)
    return (V @ R.T) * s + t


def tri_areas(V, F):
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]],
                                         V[F[:, 2]] - V[F[:, 0]]), axis=1)


def valid(V, F, min_rel_area=1e-11):
    ok, info = mm.verify_genus0(V, F)
    if not ok:
        return False, info
    d = mm.diag_of(V) if hasattr(mm, "diag_of") else \
        float(np.linalg.norm(V.max(0) - V.min(0)))
    if tri_areas(V, F).min() <= min_rel_area * d * d:
        return False, dict(info, reason="tiny triangle")
    # the checker's self-intersection test is a hard check at the ends, so the
    # inputs must pass it themselves
    if self_intersections(V, F)[0]:
        return False, dict(info, reason="self-intersecting")
    return True, info


def uv_sphere(nseg, nring):
    V = [[0, 0, 1]]
    for i in range(1, nring):
        th = np.pi * i / nring
        for j in range(nseg):
            ph = 2 * np.pi * j / nseg
            V.append([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph),
                      np.cos(th)])
    V.append([0, 0, -1])
    F = []
    ring = lambda i, j: 1 + (i - 1) * nseg + j % nseg  # noqa: E731
    for j in range(nseg):
        F.append([0, ring(1, j), ring(1, j + 1)])
    for i in range(1, nring - 1):
        for j in range(nseg):
            a, b = ring(i, j), ring(i, j + 1)
            c, d = ring(i + 1, j + 1), ring(i + 1, j)
            F += [[a, d, c], [a, c, b]]
    s = len(V) - 1
    for j in range(nseg):
        F.append([s, ring(nring - 1, j + 1), ring(nring - 1, j)])
    return mm.orient_outward(np.array(V, float), np.array(F))


def tube_mesh(n_around, n_along, length, radius):
    """Capped cylinder along x with fan caps."""
    V, F = [], []
    for i in range(n_along + 1):
        x = -length / 2 + length * i / n_along
        for j in range(n_around):
            a = 2 * np.pi * j / n_around
            V.append([x, radius * np.cos(a), radius * np.sin(a)])
    c0 = len(V)
    V.append([-length / 2, 0, 0])
    c1 = len(V)
    V.append([length / 2, 0, 0])
    idx = lambda i, j: i * n_around + j % n_around  # noqa: E731
    for i in range(n_along):
        for j in range(n_around):
            a, b = idx(i, j), idx(i, j + 1)
            c, d = idx(i + 1, j + 1), idx(i + 1, j)
            F += [[a, b, c], [a, c, d]]
    for j in range(n_around):
        F.append([c0, idx(0, j + 1), idx(0, j)])
        F.append([c1, idx(n_along, j), idx(n_along, j + 1)])
    return mm.orient_outward(np.array(V, float), np.array(F))


def random_field(rng, n_terms, max_freq):
    """Smooth random scalar function of unit directions."""
    dirs = rng.normal(size=(n_terms, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    freq = rng.uniform(1, max_freq, n_terms)
    phase = rng.uniform(0, 2 * np.pi, n_terms)
    amp = rng.normal(size=n_terms) / np.sqrt(n_terms)

    def f(U):
        return (amp[None, :] * np.cos(freq[None, :] * (U @ dirs.T) +
                                      phase[None, :])).sum(1)
    return f


def shear(V, rng, strength):
    """y += f(x, z) along a random frame: a bijection of space."""
    R = random_rotation(rng)
    W = V @ R.T
    ext = W.max(0) - W.min(0)
    k = rng.uniform(0.5, 2.5) * 2 * np.pi / max(ext[0], 1e-9)
    k2 = rng.uniform(0, 1.5) * 2 * np.pi / max(ext[2], 1e-9)
    a = strength * ext[1] * rng.uniform(0.3, 1.0)
    W[:, 1] += a * np.sin(k * W[:, 0] + rng.uniform(0, 6)) * \
        np.cos(k2 * W[:, 2])
    return W @ R


def twist_bend(V, rng, turns, bend):
    """Twist about x, then bend the x axis into an arc (y += c x^2 shear)."""
    x = V[:, 0]
    L = max(np.ptp(x), 1e-9)
    th = turns * 2 * np.pi * (x - x.min()) / L
    c, s = np.cos(th), np.sin(th)
    W = V.copy()
    W[:, 1] = c * V[:, 1] - s * V[:, 2]
    W[:, 2] = s * V[:, 1] + c * V[:, 2]
    W[:, 1] += bend * (2 * (x - x.mean()) / L) ** 2 * L
    return W


def decimate(V, F, target):
    if len(F) <= target:
        return V, F
    try:
        import igl
        res = igl.qslim(np.asfortranarray(V), np.asfortranarray(
            F.astype(np.int32)), int(target))
        U, G = mm.clean(np.asarray(res[0], float), np.asarray(res[1], np.int64))
        if valid(U, G)[0]:
            return U, G
    except Exception:
        pass
    return V, F


def marching(sdf, lo, hi, n):
    from skimage import measure
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    h = float((hi - lo).max() / n)
    shape = np.ceil((hi - lo) / h).astype(int) + 1
    xs = [lo[k] + h * np.arange(shape[k]) for k in range(3)]
    X, Y, Z = np.meshgrid(*xs, indexing="ij")
    S = sdf(np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])).reshape(shape)
    if S.min() >= 0 or S.max() <= 0:
        return None
    V, F, _, _ = measure.marching_cubes(S, 0.0, spacing=(h, h, h))
    V = V + lo
    F = np.asarray(F, np.int64)
    # weld and drop degenerate faces
    key = np.round(V / (h * 1e-7)).astype(np.int64)
    _, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.ravel()
    V2 = np.zeros((inv.max() + 1, 3))
    V2[inv] = V
    F = inv[F]
    F = F[(F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])]
    V2, F = mm.clean(V2, F)
    return mm.orient_outward(V2, F)


# ----------------------------------------------------------------------------
# generators: each returns (V, F, description) or None (caller retries)
# ----------------------------------------------------------------------------

def gen_star(rng, faces):
    level = int(np.clip(np.round(np.log(max(faces, 80) / 20) / np.log(4)), 1, 5))
    V, F = mm.icosphere(level)
    f = random_field(rng, 12, 6)
    r = 1 + 0.35 * f(V)
    for _ in range(rng.integers(0, 5)):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        r += rng.uniform(0.3, 1.5) * np.exp(-(1 - V @ d) * rng.uniform(30, 300))
    r = np.maximum(r, 0.15)
    return V * r[:, None], F, "star icosphere L%d" % level


def gen_sheared(rng, faces):
    V, F, _ = gen_star(rng, faces)
    for _ in range(rng.integers(1, 4)):
        V = shear(V, rng, rng.uniform(0.4, 1.5))
    return V, F, "sheared star blob"


def gen_tube(rng, faces):
    n_around = int(rng.integers(6, 24))
    n_along = max(4, faces // (2 * n_around))
    length = rng.uniform(4, 20)
    V, F = tube_mesh(n_around, n_along, length, rng.uniform(0.15, 0.6))
    V = twist_bend(V, rng, rng.uniform(0, 2), rng.uniform(0, 0.4))
    if rng.random() < 0.6:
        V = shear(V, rng, rng.uniform(0.2, 0.8))
    return V, F, "tube %dx%d len %.1f" % (n_around, n_along, length)


def gen_lobes(rng, faces):
    k = int(rng.integers(2, 5))
    C = rng.normal(size=(k, 3)) * 1.8
    Rad = rng.uniform(0.5, 1.0, k)
    neck = rng.uniform(0.08, 0.3)

    def sdf(P):
        d = np.full(len(P), np.inf)
        for c, r in zip(C, Rad):
            d = np.minimum(d, np.linalg.norm(P - c, axis=1) - r)
        for i in range(1, k):
            d = mm.smin(d, mm.seg_dist(P, C[i - 1], C[i]) - neck, 0.05)
        return d
    lo, hi = C.min(0) - 1.3, C.max(0) + 1.3
    m = marching(sdf, lo, hi, int(rng.integers(50, 90)))
    if m is None:
        return None
    V, F = decimate(*m, faces)
    return V, F, "%d lobes, neck %.2f" % (k, neck)


def gen_blob(rng, faces):
    k = int(rng.integers(3, 8))
    C = rng.normal(size=(k, 3)) * 0.8
    W = rng.uniform(0.3, 0.7, k)

    def sdf(P):
        s = np.zeros(len(P))
        for c, w in zip(C, W):
            s += np.exp(-np.sum((P - c) ** 2, 1) / (2 * w * w))
        return 0.5 - s
    lo, hi = C.min(0) - 2, C.max(0) + 2
    m = marching(sdf, lo, hi, int(rng.integers(40, 80)))
    if m is None:
        return None
    V, F = decimate(*m, faces)
    return V, F, "metaball %d" % k


def gen_boxes(rng, faces):
    n = 10
    G = np.zeros((n, n, n), bool)
    for _ in range(rng.integers(2, 7)):
        lo = rng.integers(1, n - 3, 3)
        hi = lo + rng.integers(1, 6, 3)
        G[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]] = True
    V, F, index = [], [], {}

    def vid(p):
        p = tuple(int(x) for x in p)
        if p not in index:
            index[p] = len(V)
            V.append(p)
        return index[p]
    for ax in range(3):
        e1, e2 = np.eye(3, dtype=int)[(ax + 1) % 3], np.eye(3, dtype=int)[(ax + 2) % 3]
        ea = np.eye(3, dtype=int)[ax]
        for cell in np.argwhere(G):
            for sgn in (1, -1):
                nb = cell + sgn * ea
                if (nb >= 0).all() and (nb < n).all() and G[tuple(nb)]:
                    continue
                base = cell + (ea if sgn > 0 else 0)
                q = [vid(base), vid(base + e1), vid(base + e1 + e2),
                     vid(base + e2)]
                if sgn < 0:
                    q = q[::-1]
                F += [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
    V = np.array(V, float) - n / 2
    F = np.array(F)
    return V, F, "box union (%d voxels)" % G.sum()


def gen_fan(rng, faces):
    val = int(rng.choice([64, 128, 256, 512]))
    if rng.random() < 0.5:
        V, F = uv_sphere(val, int(rng.integers(3, 12)))
        what = "uv sphere"
    else:
        V, F = tube_mesh(val, int(rng.integers(1, 6)), rng.uniform(0.5, 4), 1.0)
        what = "cylinder fan"
    V = V * rng.uniform(0.3, 2.0, 3)
    return V, F, "%s valence %d" % (what, val)


BASIC = ["star", "sheared", "tube", "lobes", "blob", "boxes", "fan"]
GENS = dict(star=gen_star, sheared=gen_sheared, tube=gen_tube,
            lobes=gen_lobes, blob=gen_blob, boxes=gen_boxes, fan=gen_fan)


def edge_faces(F):
    he = {}
    for f, t in enumerate(F):
        for k in range(3):
            he[(int(t[k]), int(t[(k + 1) % 3]))] = (f, k)
    return he


def add_slivers(V, F, rng, count):
    """Split random edges at 0.2 %-2 % of their length (needles), then flip
    edges between nearly coplanar convex triangle pairs."""
    V, F = [list(v) for v in V], [list(t) for t in F]
    for _ in range(count):
        he = edge_faces(F)
        f = int(rng.integers(len(F)))
        k = int(rng.integers(3))
        a, b = F[f][k], F[f][(k + 1) % 3]
        g, kg = he[(b, a)]
        t = rng.uniform(0.002, 0.02)
        p = (1 - t) * np.array(V[a]) + t * np.array(V[b])
        m = len(V)
        V.append(list(p))
        c = F[f][(k + 2) % 3]
        d = F[g][(kg + 2) % 3]
        F[f] = [a, m, c]
        F.append([m, b, c])
        F[g] = [b, m, d]
        F.append([m, a, d])
    V, F = np.array(V), np.array(F)
    # flips of flat pairs
    for _ in range(count):
        he = edge_faces(F)
        f = int(rng.integers(len(F)))
        k = int(rng.integers(3))
        a, b = int(F[f][k]), int(F[f][(k + 1) % 3])
        g, kg = he[(b, a)]
        c, d = int(F[f][(k + 2) % 3]), int(F[g][(kg + 2) % 3])
        if (c, d) in he or (d, c) in he:
            continue
        n1 = np.cross(V[b] - V[a], V[c] - V[a])
        n2 = np.cross(V[a] - V[b], V[d] - V[b])
        m1 = np.cross(V[d] - V[c], V[a] - V[c])   # new faces (c, a, d)...
        m2 = np.cross(V[c] - V[d], V[b] - V[d])   # ... and (d, b, c)
        if n1 @ n2 < 0.999 * np.linalg.norm(n1) * np.linalg.norm(n2):
            continue
        if m1 @ n1 <= 0 or m2 @ n1 <= 0:
            continue
        F[f] = [c, a, d]
        F[g] = [d, b, c]
    return V, F


def remesh_copy(V, F, rng):
    import igl
    U, G = igl.upsample(V, F, 1)
    U, G = np.asarray(U, float), np.asarray(G, np.int64)
    perm = rng.permutation(len(U))
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(U))
    U = U[perm]
    G = inv[G]
    G = G[rng.permutation(len(G))]
    r = rng.integers(0, 3, len(G))
    G = np.stack([np.roll(t, s) for t, s in zip(G, r)])
    return U, G


def make_mesh(kind, rng, faces, tries=8):
    for _ in range(tries):
        if kind == "slivers":
            base = str(rng.choice(BASIC))
            out = make_mesh(base, rng, faces)
            if out is None:
                continue
            V, F, d = out
            V, F = add_slivers(V, F, rng, int(rng.integers(5, 40)))
            d = "slivers on " + d
        elif kind == "remeshed":
            out = make_mesh(str(rng.choice(BASIC)), rng, max(faces // 4, 100))
            if out is None:
                continue
            V, F, d = out
            V, F = remesh_copy(V, F, rng)
            d = "upsampled " + d
        else:
            out = GENS[kind](rng, faces)
            if out is None:
                continue
            V, F, d = out
        V, F = mm.clean(V, F)
        V, F = mm.orient_outward(V, F)
        if valid(V, F)[0] and len(F) >= 4:
            return V, F, d
    return None


# ----------------------------------------------------------------------------
# running and checking
# ----------------------------------------------------------------------------

class Runner:
    def __init__(self, args):
        self.args = args
        self.bin = args.bin
        self.tmp = tempfile.mkdtemp(prefix="shape_sweep_")
        self.results = []
        self.keep = args.keep
        os.makedirs(self.keep, exist_ok=True)

    def run(self, argv, timeout=None):
        t = time.time()
        try:
            p = subprocess.run([self.bin, "shape"] + argv, capture_output=True,
                               text=True, timeout=timeout or self.args.timeout)
            rc, err = p.returncode, p.stderr
        except subprocess.TimeoutExpired:
            rc, err = "timeout", ""
        return rc, err, time.time() - t

    def check(self, a, b, out, tol, si="ends"):
        js = os.path.join(self.tmp, "check.json")
        argv = [PY, CHECK, "--si", si, "--json", js, a, b, out]
        if tol is not None:
            argv[2:2] = ["--hausdorff-tol", repr(tol)]
        p = subprocess.run(argv, capture_output=True, text=True)
        if not os.path.exists(js):
            return None, p.stdout + p.stderr
        with open(js) as fh:
            rep = json.load(fh)
        os.remove(js)
        return rep, p.stdout

    def record(self, case, method, ok, detail, files=(), cmd="", **extra):
        r = dict(case=case, method=method, ok=bool(ok), detail=detail, **extra)
        self.results.append(r)
        if not ok:
            dest = os.path.join(self.keep, "%s_%s" % (case, method))
            os.makedirs(dest, exist_ok=True)
            for f in files:
                if os.path.isfile(f):
                    shutil.copy(f, dest)
            with open(os.path.join(dest, "README.txt"), "w") as fh:
                fh.write("%s\n%s\n%s\n" % (cmd, detail, json.dumps(extra)))
        if not self.args.quiet or not ok:
            print("  %-4s %-22s %s %s" % ("ok" if ok else "FAIL", method, detail,
                                          "" if ok else "-> " + cmd))
        sys.stdout.flush()


def write_obj(path, V, F):
    mm.write_obj(path, V, F)


def frame_files(out):
    if not os.path.isdir(out):
        return []
    return sorted(f for f in os.listdir(out) if f.endswith(".obj"))


def read_frames(out):
    return [read_obj(os.path.join(out, f)) for f in frame_files(out)]


def point_triangle_distance(P, A, B, C):
    """Row-wise distance of points P to triangles ABC, computed relative to A
    (so that far-from-origin coordinates lose nothing to cancellation)."""
    p, b, c = P - A, B - A, C - A
    n = np.cross(b, c)
    nn = np.einsum("ij,ij->i", n, n)
    h = np.einsum("ij,ij->i", p, n) / nn
    q = p - h[:, None] * n
    u = np.einsum("ij,ij->i", np.cross(q, c), n) / nn
    v = np.einsum("ij,ij->i", np.cross(b, q), n) / nn
    inside = (u >= 0) & (v >= 0) & (u + v <= 1)

    def seg(s0, s1):
        e = s1 - s0
        t = np.clip(np.einsum("ij,ij->i", p - s0, e) /
                    np.maximum(np.einsum("ij,ij->i", e, e), 1e-300), 0, 1)
        return np.linalg.norm(p - s0 - t[:, None] * e, axis=1)
    z = np.zeros_like(b)
    d = np.minimum(np.minimum(seg(z, b), seg(z, c)), seg(b, c))
    return np.where(inside, np.abs(h) * np.sqrt(nn), d)


def vertex_hausdorff(VI, FI, VF):
    """Largest distance of a frame vertex to the input surface, relative to
    the input's diagonal: igl picks the nearest face, the distance to it is
    recomputed accurately (an upper bound of the true distance). Input
    vertices are checked bitwise separately."""
    import igl
    _, fid, _ = igl.point_mesh_squared_distance(VF, VI, FI)
    T = FI[fid]
    d = point_triangle_distance(VF, VI[T[:, 0]], VI[T[:, 1]], VI[T[:, 2]])
    return float(d.max() / np.linalg.norm(VI.max(0) - VI.min(0)))


def accurate_hausdorff(VI, FI, VF, FF, samples=20000, seed=0):
    """Two-sided Hausdorff estimate like check_interp's (all vertices plus
    area-weighted samples of both meshes), with every distance recomputed
    accurately to the face igl found (igl's own distance is off by up to
    ~1e-9 x diag on slivers)."""
    import igl
    from check_interp import sample_surface
    rng = np.random.default_rng(seed)

    def one(P, V, F):
        _, fid, _ = igl.point_mesh_squared_distance(P, V, F)
        T = F[fid]
        return point_triangle_distance(P, V[T[:, 0]], V[T[:, 1]], V[T[:, 2]]).max()
    d = max(one(np.vstack([VF, sample_surface(VF, FF, samples, rng)]), VI, FI),
            one(np.vstack([VI, sample_surface(VI, FI, samples, rng)]), VF, FF))
    return float(d / np.linalg.norm(VI.max(0) - VI.min(0)))


def check_landmarks_shared(out, VA, VB, pairs):
    fr = read_frames(out)
    V0, V1 = fr[0][0], fr[-1][0]
    bad = 0
    for a, b in pairs:
        i0 = np.flatnonzero(np.all(V0 == VA[a], axis=1))
        i1 = np.flatnonzero(np.all(V1 == VB[b], axis=1))
        if len(np.intersect1d(i0, i1)) != 1:
            bad += 1
    return bad


def read_glb(path):
    with open(path, "rb") as fh:
        data = fh.read()
    magic, ver, length = struct.unpack_from("<4sII", data, 0)
    if magic != b"glTF" or ver != 2 or length != len(data):
        return None
    clen, ctype = struct.unpack_from("<I4s", data, 12)
    return json.loads(data[20:20 + clen])


def exact_check(R, case, method, a, b, out, cmd, files, landmarks=None,
                VA=None, VB=None, glb=False, vol_min=None, tol=1e-12):
    rep, text = R.check(a, b, out, tol)
    if rep is None:
        R.record(case, method, False, "checker could not run: " + text[-300:],
                 files, cmd)
        return
    ea, eb = rep["endpoints"]["A_vs_frame0"], rep["endpoints"]["B_vs_last"]
    h = max(ea["hausdorff_rel"], eb["hausdorff_rel"])
    problems = [k for k, v in rep["checks"].items()
                if not v and k != "positive_volume_all_frames"]
    h_acc = None
    if "endpoint_hausdorff" in problems:
        # igl's point-triangle distance is inaccurate on slivers: recompute
        fr = read_frames(out)
        VA_, FA_ = read_obj(a)
        VB_, FB_ = read_obj(b)
        h_acc = max(accurate_hausdorff(VA_, FA_, *fr[0]),
                    accurate_hausdorff(VB_, FB_, *fr[-1]))
        if h_acc <= tol:
            problems.remove("endpoint_hausdorff")
    for side, e in (("A", ea), ("B", eb)):
        if e["input_vertices_bitwise"] != e["input_vertices"]:
            problems.append("%s: %d of %d vertices bitwise" % (
                side, e["input_vertices_bitwise"], e["input_vertices"]))
    if landmarks:
        nb = check_landmarks_shared(out, VA, VB, landmarks)
        if nb:
            problems.append("%d landmark pairs not one shared vertex" % nb)
    if glb:
        g = read_glb(os.path.join(out, "morph.glb"))
        nv = rep["frames"][0]["vertices"]
        if g is None:
            problems.append("morph.glb unreadable")
        else:
            prim = g["meshes"][0]["primitives"][0]
            cnt = g["accessors"][prim["attributes"]["POSITION"]]["count"]
            if cnt != nv or not prim.get("targets"):
                problems.append("morph.glb: %d positions, targets %s" % (
                    cnt, bool(prim.get("targets"))))
    vr = rep["motion"]["min_volume_ratio"]
    if vol_min is not None and (vr is None or vr < vol_min):
        problems.append("min volume ratio %.3f < %.2f" % (vr or 0, vol_min))
    if h_acc is not None:
        h = h_acc
    detail = "H=%.2e%s V=%d F=%d%s" % (h, "" if h_acc is None else
                                        " (accurate; checker %.2e)" % max(
                                            ea["hausdorff_rel"], eb["hausdorff_rel"]),
                                        rep["frames"][0]["vertices"],
                                      rep["frames"][0]["faces"],
                                      "" if vol_min is None else
                                      " volmin=%.3f" % vr)
    if problems:
        detail += " " + "; ".join(problems)
    R.record(case, method, not problems, detail, files, cmd, hausdorff=h)


def topology_check(R, case, method, a, b, out, cmd, files, frames,
                   first_exact=False):
    """Approximate methods: frames share one closed genus-0 topology."""
    rep, text = R.check(a, b, out, None, si="none")
    if rep is None:
        R.record(case, method, False, "checker could not run: " + text[-300:],
                 files, cmd)
        return
    problems = []
    if len(rep["frames"]) != frames:
        problems.append("%d frames" % len(rep["frames"]))
    for k in ("shared_topology", "genus0_closed_manifold"):
        if not rep["checks"][k]:
            problems.append(k)
    ea = rep["endpoints"]["A_vs_frame0"]
    if first_exact and (ea["input_vertices_bitwise"] != ea["input_vertices"]
                        or ea["hausdorff_rel"] > 1e-12
                        or ea["flipped_vs_input"]):
        problems.append("frame 1 is not A (H=%.2e, %d/%d bitwise)" % (
            ea["hausdorff_rel"], ea["input_vertices_bitwise"],
            ea["input_vertices"]))
    eb = rep["endpoints"]["B_vs_last"]
    detail = "H_A=%.2e H_B=%.2e V=%d" % (ea["hausdorff_rel"], eb["hausdorff_rel"],
                                         rep["frames"][0]["vertices"])
    if problems:
        detail += " " + "; ".join(problems)
    R.record(case, method, not problems, detail, files, cmd)


def extreme_landmarks(VA, VB, rng, k):
    """Pairs of extreme vertices along shared random directions (VA, VB in
    their canonical frames)."""
    pairs, ua, ub = [], set(), set()
    for _ in range(4 * k):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        a, b = int(np.argmax(VA @ d)), int(np.argmax(VB @ d))
        if a in ua or b in ub:
            continue
        ua.add(a)
        ub.add(b)
        pairs.append([a, b])
        if len(pairs) == k:
            break
    return pairs


def run_case(R, idx, rng, args):
    kinds = args.only or BASIC + ["slivers", "remeshed"]
    case = "c%03d" % idx
    d = os.path.join(R.tmp, case)
    os.makedirs(d, exist_ok=True)
    roll = rng.random()
    faces = int(np.exp(rng.uniform(np.log(100), np.log(args.max_faces))))
    sys.stdout.flush()
    if roll < 0.15:
        # matching: same topology, smooth deformation; ARAP against a 180° turn
        out = make_mesh(str(rng.choice(kinds)), rng, faces)
        if out is None:
            return
        V, F, desc = out
        VA = place(V, rng)
        for strength in (0.3, 0.1, 0.03, 0.0):
            VB = VA.copy()
            for _ in range(2):
                VB = shear(VB, rng, strength)
            if valid(VB, F)[0]:
                break
        a, b = os.path.join(d, "A.obj"), os.path.join(d, "B.obj")
        write_obj(a, VA, F)
        write_obj(b, VB, F)
        print("%s matching: %s, F=%d" % (case, desc, len(F)))
        o = os.path.join(d, "lin")
        argv = [a, b, "--method", "matching", "--frames", "4", "-o", o]
        rc, err, t = R.run(argv)
        cmd = "inbetween shape " + " ".join(argv)
        if rc != 0:
            R.record(case, "matching", False, "rc=%s %s" % (rc, err.strip()[-300:]),
                     [a, b], cmd)
        else:
            exact_check(R, case, "matching", a, b, o, cmd, [a, b])
        # ARAP, 180° about a random axis through the centroid
        c = VA.mean(0)
        Rot = axis_rotation(rng.normal(size=3), np.pi)
        VR = (VA - c) @ Rot.T + c
        r = os.path.join(d, "R.obj")
        write_obj(r, VR, F)
        o = os.path.join(d, "arap")
        argv = [a, r, "--method", "matching", "--interp", "arap", "--frames",
                "7", "-o", o, "--format", "obj,glb"]
        rc, err, t = R.run(argv)
        cmd = "inbetween shape " + " ".join(argv)
        if rc != 0:
            R.record(case, "matching-arap-180", False,
                     "rc=%s %s" % (rc, err.strip()[-300:]), [a, r], cmd)
        else:
            exact_check(R, case, "matching-arap-180", a, r, o, cmd, [a, r],
                        glb=True, vol_min=0.95)
        return
    if roll < 0.27:
        # star method on star-shaped inputs; refusal on a non-star one
        A = make_mesh("star", rng, faces)
        B = make_mesh(str(rng.choice(["star", "fan", "sheared"])), rng, faces)
        if A is None or B is None:
            return
        a, b = os.path.join(d, "A.obj"), os.path.join(d, "B.obj")
        write_obj(a, place(A[0], rng), A[1])
        write_obj(b, place(B[0], rng), B[1])
        star_b = mm.star_kernel(B[0], B[1])[0]
        print("%s star: %s × %s (B star: %s)" % (case, A[2], B[2], star_b))
        o = os.path.join(d, "star")
        lvl = str(int(rng.integers(2, 5)))
        argv = [a, b, "--method", "star", "--level", lvl, "--frames", "3", "-o", o]
        rc, err, t = R.run(argv)
        cmd = "inbetween shape " + " ".join(argv)
        if rc == 0:
            if not star_b and "sheared" in B[2]:
                # a sheared blob may still be star-shaped by luck; the kernel LP
                # says it is not: the CLI must refuse
                R.record(case, "star", False, "non-star B accepted", [a, b], cmd)
            else:
                topology_check(R, case, "star", a, b, o, cmd, [a, b], 3)
        else:
            msg = err.strip()
            good = (not star_b) and rc not in (101, "timeout") and \
                "b.obj" in msg.lower() and ("ray" in msg or "star" in msg) and \
                not frame_files(o)
            R.record(case, "star-refusal" if not star_b else "star", good,
                     "rc=%s %s" % (rc, msg[-300:]), [a, b], cmd)
        return
    if roll < 0.35:
        A = make_mesh("tube", rng, faces)
        B = make_mesh(str(rng.choice(["tube", "star", "lobes"])), rng, faces)
        if A is None or B is None:
            return
        a, b = os.path.join(d, "A.obj"), os.path.join(d, "B.obj")
        write_obj(a, place(A[0], rng), A[1])
        write_obj(b, place(B[0], rng), B[1])
        print("%s axial: %s × %s" % (case, A[2], B[2]))
        o = os.path.join(d, "axial")
        argv = [a, b, "--method", "axial", "--slices", str(int(rng.integers(8, 64))),
                "--rays", str(int(rng.integers(8, 64))), "--frames", "3", "-o", o]
        rc, err, t = R.run(argv)
        cmd = "inbetween shape " + " ".join(argv)
        if rc == 0:
            topology_check(R, case, "axial", a, b, o, cmd, [a, b], 3)
        else:
            msg = err.strip()
            # a refusal naming the first bad slice, or the automatic axis missing
            # the object (a bent tube), is a clean outcome
            good = rc not in (101, "timeout") and ("slice" in msg or "axis" in msg) \
                and not frame_files(o)
            R.record(case, "axial-refusal", good, "rc=%s %s" % (rc, msg[-300:]),
                     [a, b], cmd)
        return
    # pair: sphere (+glb, landmarks), remesh, recursive
    ka, kb = str(rng.choice(kinds)), str(rng.choice(kinds))
    A = make_mesh(ka, rng, faces)
    fb = int(np.exp(rng.uniform(np.log(100), np.log(args.max_faces))))
    B = make_mesh(kb, rng, fb)
    if A is None or B is None:
        return
    exact = rng.random() < 0.3
    VA, VB = place(A[0], rng, exact and ka == "boxes"), place(B[0], rng, exact and kb == "boxes")
    a, b = os.path.join(d, "A.obj"), os.path.join(d, "B.obj")
    write_obj(a, VA, A[1])
    write_obj(b, VB, B[1])
    print("%s pair: %s (F=%d) × %s (F=%d)" % (case, A[2], len(A[1]), B[2], len(B[1])))
    glb = rng.random() < 0.3
    o = os.path.join(d, "sphere")
    argv = [a, b, "--method", "sphere", "--frames", "4", "-o", o] + \
        (["--format", "obj,glb"] if glb else [])
    rc, err, t = R.run(argv)
    cmd = "inbetween shape " + " ".join(argv)
    if rc != 0:
        R.record(case, "sphere", False, "rc=%s %s" % (rc, err.strip()[-300:]),
                 [a, b], cmd)
    else:
        exact_check(R, case, "sphere", a, b, o, cmd, [a, b], glb=glb)
    if rng.random() < 0.5:
        k = int(rng.choice([3, 6, 12, 32]))
        pairs = extreme_landmarks(A[0], B[0], rng, k)
        lm = os.path.join(d, "pairs.json")
        with open(lm, "w") as fh:
            json.dump(pairs, fh)
        meth = str(rng.choice(["sphere", "remesh"]))
        o = os.path.join(d, "lm_" + meth)
        argv = [a, b, "--method", meth, "--landmarks", lm, "--frames", "3", "-o", o]
        rc, err, t = R.run(argv)
        cmd = "inbetween shape " + " ".join(argv)
        name = "%s+%dlm" % (meth, len(pairs))
        if rc != 0:
            msg = err.strip()
            # a refusal of an inconsistent (mirrored) set is a clean outcome
            good = rc not in (101, "timeout") and "pairs.json" in msg and \
                "inconsistent" in msg.lower() and not frame_files(o)
            R.record(case, name if not good else name + "-refused", good,
                     "rc=%s %s" % (rc, msg[-300:]), [a, b, lm], cmd)
        elif meth == "sphere":
            exact_check(R, case, name, a, b, o, cmd, [a, b, lm], landmarks=pairs,
                        VA=VA, VB=VB)
        else:
            topology_check(R, case, name, a, b, o, cmd, [a, b, lm], 3,
                           first_exact=True)
    if rng.random() < 0.3:
        o = os.path.join(d, "remesh")
        argv = [a, b, "--method", "remesh", "--frames", "3", "-o", o]
        rc, err, t = R.run(argv)
        cmd = "inbetween shape " + " ".join(argv)
        if rc != 0:
            R.record(case, "remesh", False, "rc=%s %s" % (rc, err.strip()[-300:]),
                     [a, b], cmd)
        else:
            topology_check(R, case, "remesh", a, b, o, cmd, [a, b], 3, first_exact=True)
    if len(A[1]) + len(B[1]) <= args.recursive_faces and rng.random() < 0.5:
        o = os.path.join(d, "recursive")
        argv = [a, b, "--method", "recursive", "--frames", "3", "-o", o]
        rc, err, t = R.run(argv)
        cmd = "inbetween shape " + " ".join(argv)
        if rc != 0:
            R.record(case, "recursive", False, "rc=%s %s" % (rc, err.strip()[-300:]),
                     [a, b], cmd)
        else:
            exact_check(R, case, "recursive", a, b, o, cmd, [a, b])
            nv = len(mm_read_vertices(os.path.join(o, "frame_0001.obj")))
            bound = 2 * max(len(VA), len(VB))
            if nv > bound:
                R.record(case, "recursive-bound", False,
                         "%d vertices > %d" % (nv, bound), [a, b], cmd)


def mm_read_vertices(path):
    with open(path) as fh:
        return [ln for ln in fh if ln.startswith("v ")]


# ----------------------------------------------------------------------------
# bad input
# ----------------------------------------------------------------------------

def bad_input(R):
    d = os.path.join(R.tmp, "bad")
    os.makedirs(d, exist_ok=True)
    V, F = mm.icosphere(1)
    good = os.path.join(d, "good.obj")
    write_obj(good, V, F)
    nv = len(V)

    def w(name, text):
        p = os.path.join(d, name)
        with open(p, "w") as fh:
            fh.write(text)
        return p
    base = "".join("v %r %r %r\n" % tuple(float(x) for x in v) for v in V)
    faces = "".join("f %d %d %d\n" % tuple(t + 1) for t in F)
    tV, tF = mm.torus_mesh(1.0, 0.35, 16, 8)
    torus = os.path.join(d, "torus.obj")
    write_obj(torus, tV, tF)
    # two tetrahedra sharing one vertex (non-manifold vertex)
    T, TF = mm.tetrahedron()
    bow = os.path.join(d, "bowtie.obj")
    write_obj(bow, np.vstack([T, T[1:] * -1 + 2 * T[0]]),
              np.vstack([TF, np.where(TF == 0, 0, TF + 3)[:, ::-1]]))
    # three triangles on one edge
    fin = w("fin.obj", base + faces + "v 9 9 9\nf 1 2 %d\n" % (nv + 1))
    cases = [
        ("obj-bad-float", [w("badfloat.obj", base.replace("v ", "v x", 1) + faces), good],
         "badfloat.obj"),
        ("obj-index-range", [w("range.obj", base + faces + "f 1 2 %d\n" % (nv + 5)), good],
         "range.obj"),
        ("obj-index-zero", [w("zero.obj", base + faces + "f 0 1 2\n"), good], "zero.obj"),
        ("obj-two-coords", [w("twocoord.obj", "v 1 2\n" + base + faces), good],
         "twocoord.obj"),
        ("obj-empty", [w("empty.obj", ""), good], "empty.obj"),
        ("obj-nan", [w("nan.obj", base.replace("v ", "v nan ", 1).replace("nan ", "nan", 1)
                       + faces), good], "nan.obj"),
        ("obj-missing", [os.path.join(d, "missing.obj"), good], "missing.obj"),
        ("obj-ext", [w("mesh.xyz", base), good], "mesh.xyz"),
        ("open-mesh", [w("open.obj", base + "".join(faces.splitlines(True)[1:])), good],
         "open.obj"),
        ("two-components", [w("two.obj", base + faces + "".join(
            "v %r %r %r\n" % tuple(float(x) + 5 for x in v) for v in V) + "".join(
            "f %d %d %d\n" % tuple(t + 1 + nv) for t in F)), good], "two.obj"),
        ("genus-1", [torus, good], "torus.obj"),
        ("genus-1-B", [good, torus], "torus.obj"),
        ("non-manifold-vertex", [bow, good], "bowtie.obj"),
        ("non-manifold-edge", [fin, good], "fin.obj"),
        ("flipped-face", [w("flip.obj", base + faces.replace(
            "f %d %d %d\n" % tuple(F[0] + 1), "f %d %d %d\n" % tuple(F[0][::-1] + 1))), good],
         "flip.obj"),
        ("repeated-vertex-face", [w("rep.obj", base + faces + "f 1 1 2\n"), good], "rep.obj"),
    ]
    lmcases = [
        ("lm-not-json", "[[0, 1], ", "pairs"),
        ("lm-not-list", '{"a": 1}', "pairs"),
        ("lm-bad-pair", "[[0, 1, 2]]", "pair 0"),
        ("lm-negative", "[[0, 1], [-1, 2]]", "pair 1"),
        ("lm-float", "[[0.5, 1]]", "pair 0"),
        ("lm-range-A", "[[0, 1], [%d, 2]]" % (nv + 3), "pair 1"),
        ("lm-range-B", "[[0, 1], [2, %d]]" % (10 ** 6), "pair 1"),
        ("lm-repeat", "[[0, 1], [0, 2]]", "pair 1"),
        ("lm-too-many", json.dumps([[i, i] for i in range(33)]), "33"),
        ("lm-missing", None, "nolm.json"),
    ]
    for name, text, needle in lmcases:
        p = os.path.join(d, name + ".json") if text is not None else \
            os.path.join(d, "nolm.json")
        if text is not None:
            with open(p, "w") as fh:
                fh.write(text)
        for meth in ("sphere", "recursive"):
            cases.append(("%s-%s" % (name, meth),
                          [good, good, "--method", meth, "--landmarks", p],
                          needle if needle != "pairs" else os.path.basename(p)))
    cases += [
        ("lm-with-star", [good, good, "--method", "star", "--landmarks",
                          os.path.join(d, "lm-bad-pair.json")], "landmarks"),
        ("frames-1", [good, good, "--frames", "1"], "--frames"),
        ("frames-0", [good, good, "--frames", "0"], "--frames"),
        ("frames-neg", [good, good, "--frames", "-3"], "-3"),
        ("level-99", [good, good, "--method", "star", "--level", "99"], "--level"),
        ("slices-0", [good, good, "--method", "axial", "--slices", "0"], "slices"),
        ("rays-0", [good, good, "--method", "axial", "--rays", "0"], "rays"),
        ("rays-2", [good, good, "--method", "axial", "--rays", "2"], "rays"),
        ("rays-huge", [good, good, "--method", "axial", "--rays", "100000000"], "rays"),
        ("slices-huge", [good, good, "--method", "axial", "--slices", "100000000"],
         "slices"),
        ("bad-format", [good, good, "--format", "stl"], "format"),
        ("bad-method", [good, good, "--method", "magic"], "method"),
        ("matching-mismatch", [good, torus, "--method", "matching"], "topology"),
    ]
    outfile = w("not_a_dir", "x")
    cases.append(("output-is-file", [good, good, "-o", outfile], "not_a_dir"))
    for name, argv, needle in cases:
        o = os.path.join(d, "out_" + name)
        full = list(argv)
        if "-o" not in full:
            full += ["-o", o, "--frames", "3"] if "--frames" not in full else ["-o", o]
        rc, err, t = R.run(full, timeout=60)
        msg = err.strip()
        cmd = "inbetween shape " + " ".join(full)
        problems = []
        if rc == 0:
            problems.append("exit 0")
        if rc == 101 or "panicked" in msg:
            problems.append("panic")
        if rc == "timeout":
            problems.append("timeout")
        if needle.lower() not in msg.lower():
            problems.append("message does not name %r" % needle)
        if name != "output-is-file" and frame_files(o):
            problems.append("%d frame files written" % len(frame_files(o)))
        R.record("bad", name, not problems, "rc=%s %s%s" % (
            rc, msg.splitlines()[-1][:200] if msg else "",
            (" [" + "; ".join(problems) + "]") if problems else ""),
            [a for a in argv if isinstance(a, str) and os.path.isfile(a)], cmd)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", required=True)
    ap.add_argument("--cases", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-faces", type=int, default=6000)
    ap.add_argument("--recursive-faces", type=int, default=6000,
                    help="run recursive only when F_A + F_B is at most this")
    ap.add_argument("--timeout", type=float, default=180)
    ap.add_argument("--only", type=lambda s: s.split(","), default=None)
    ap.add_argument("--keep", default="/work/notes/session7/shape_cases")
    ap.add_argument("--bad-input", action="store_true")
    ap.add_argument("--no-cases", action="store_true")
    ap.add_argument("--first-case", type=int, default=0)
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args()
    R = Runner(args)
    t0 = time.time()
    if args.bad_input:
        print("bad input:")
        bad_input(R)
    if not args.no_cases:
        for i in range(args.first_case, args.cases):
            rng = np.random.default_rng([args.seed, i])
            run_case(R, i, rng, args)
    by = {}
    for r in R.results:
        m = r["method"] if r["case"] != "bad" else "bad-input"
        base = m.split("+")[0]
        s = by.setdefault(base, dict(cases=0, fail=0, worst=0.0))
        s["cases"] += 1
        s["fail"] += 0 if r["ok"] else 1
        if "hausdorff" in r and r["ok"]:
            s["worst"] = max(s["worst"], r["hausdorff"])
    print("\nsummary (seed %d, %d cases, %.0f s):" % (args.seed, args.cases,
                                                   time.time() - t0))
    for m, s in sorted(by.items()):
        print("  %-22s %4d runs %3d failures  worst H %.2e" % (
            m, s["cases"], s["fail"], s["worst"]))
    fails = [r for r in R.results if not r["ok"]]
    for r in fails:
        print("  FAIL %s %s: %s" % (r["case"], r["method"], r["detail"][:200]))
    shutil.rmtree(R.tmp, ignore_errors=True)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
