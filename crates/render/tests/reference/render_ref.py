#!/usr/bin/env python3
"""Independent reference renderer for the golden images of inbetween-render.

It does not rasterize: every pixel centre (x + 1/2, y + 1/2) shoots a ray from the camera
(numpy, float64) and intersects the analytic scene (triangles with Moller-Trumbore, lines
as screen-space capsules whose depth is interpolated as 1/d, discs for points); 2D shapes
are tested with point-in-polygon and distance-to-curve at the pixel centre. The shading
formula, camera and colour conventions are re-derived from the crate's documentation
(render::Lights, render::Camera), not taken from its code.

Each image is rendered 5 times: at the pixel centres and with the sample point shifted by
+-1/100 px in x and y (+-1/4 px for the 2D shapes, which tiny-skia snaps to 1/64 px and
flattens into segments). Pixels whose 8-bit value changes under those shifts lie on an edge
to within 1/100 px; they are written to <name>.unstable.png (white) and the Rust test skips
them. All other pixels must match within 2/255 per channel.

Run:  /work/.venv-anchors/bin/python crates/render/tests/reference/render_ref.py
"""
import math
import os
import sys

import numpy as np
from PIL import Image

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "golden")


def srgb_to_linear(c):
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c):
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1 / 2.4) - 0.055)


def to8(c):
    return np.floor(np.clip(c, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def normalize(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


# Default lights of render::Lights::DEFAULT (view space: +X right, +Y up, +Z to the viewer).
KEY = ((-1.0, 1.0, 1.0), 0.75)
FILL = ((1.0, 0.0, 0.5), 0.25)
AMBIENT = 0.15


class Cam:
    def __init__(self, pos, target, up=(0, 1, 0), fov_deg=40.0, near=0.01, far=1000.0, w=64, h=64):
        self.e = np.array(pos, float)
        f = normalize(np.array(target, float) - self.e)
        r = normalize(np.cross(f, up))
        u = np.cross(r, f)
        self.f, self.r, self.u = f, r, u
        self.t = math.tan(math.radians(fov_deg) / 2)
        self.a = w / h
        self.w, self.h = w, h
        self.near, self.far = near, far

    def rays(self, dx, dy):
        i, j = np.meshgrid(np.arange(self.w) + 0.5 + dx, np.arange(self.h) + 0.5 + dy)
        xn = 2 * i / self.w - 1
        yn = 1 - 2 * j / self.h
        d = self.f + (xn * self.t * self.a)[..., None] * self.r + (yn * self.t)[..., None] * self.u
        return i, j, d  # unnormalised: depth of e + s*d is s (since d.f = 1)

    def project(self, p):
        q = np.asarray(p, float) - self.e
        d = q @ self.f
        x = q @ self.r
        y = q @ self.u
        sx = (x / (d * self.t * self.a) + 1) / 2 * self.w
        sy = (1 - y / (d * self.t)) / 2 * self.h
        return np.stack([sx, sy], -1), d

    def light_world(self, v):
        v = np.array(v, float)
        return normalize(v[0] * self.r + v[1] * self.u - v[2] * self.f)


def polygons_to_tris(pos, polys):
    tris, normals = [], []
    for poly in polys:
        p = pos[list(poly)]
        n = np.zeros(3)
        for k in range(len(poly)):  # Newell
            n += np.cross(p[k], p[(k + 1) % len(poly)])
        n = normalize(n)
        for k in range(1, len(poly) - 1):
            tris.append((poly[0], poly[k], poly[k + 1]))
            normals.append(n)
    return np.array(tris), np.array(normals)


def raycast(cam, d, pos, tris):
    """Nearest hit depth (inf if none) and triangle index per ray."""
    H, W, _ = d.shape
    best = np.full((H, W), np.inf)
    idx = np.full((H, W), -1)
    o = cam.e
    for k, (a, b, c) in enumerate(tris):
        v0, v1, v2 = pos[a], pos[b], pos[c]
        e1, e2 = v1 - v0, v2 - v0
        pv = np.cross(d, e2)
        det = pv @ e1
        ok = np.abs(det) > 1e-300
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = o - v0
        uu = (pv @ tv) * inv
        qv = np.cross(tv, e1)
        vv = (d @ qv) * inv
        s = (qv @ e2) * inv
        hit = ok & (uu >= 0) & (vv >= 0) & (uu + vv <= 1) & (s >= cam.near) & (s <= cam.far)
        closer = hit & (s < best)
        best = np.where(closer, s, best)
        idx = np.where(closer, k, idx)
    return best, idx


def shade(cam, normals, idx, albedo_srgb, d):
    n = normals[np.maximum(idx, 0)]
    # Two-sided: flip normals that face away from the viewer (ray direction d).
    facing = np.sum(n * d, -1) < 0
    n = np.where(facing[..., None], n, -n)
    k = AMBIENT
    for (ldir, inten) in (KEY, FILL):
        lw = cam.light_world(ldir)
        k = k + inten * np.maximum(0.0, n @ lw)
    c = srgb_to_linear(albedo_srgb)[None, None, :] * k[..., None]
    return linear_to_srgb(np.clip(c, 0, 1))


def capsule(i, j, a, b, half):
    """Screen-space capsule test; returns mask and segment parameter s."""
    ab = b - a
    l2 = ab @ ab
    px, py = i - a[0], j - a[1]
    s = np.clip((px * ab[0] + py * ab[1]) / l2, 0, 1) if l2 > 0 else np.zeros_like(i)
    qx, qy = a[0] + s * ab[0], a[1] + s * ab[1]
    return (i - qx) ** 2 + (j - qy) ** 2 <= half * half, s


def render3d(cam, meshes, lines, points, bg, bias=0.01, dx=0.0, dy=0.0):
    i, j, d = cam.rays(dx, dy)
    img = np.zeros((cam.h, cam.w, 3))
    img[:] = bg[:3]
    depth = np.full((cam.h, cam.w), np.inf)
    all_lines = []
    for (pos, polys, albedo, wire) in meshes:
        tris, normals = polygons_to_tris(pos, polys)
        best, idx = raycast(cam, d, pos, tris)
        col = shade(cam, normals, idx, albedo, d)
        closer = best < depth
        img = np.where(closer[..., None], col, img)
        depth = np.minimum(depth, best)
        if wire is not None:
            edges = set()
            for poly in polys:
                for k in range(len(poly)):
                    a, b = poly[k], poly[(k + 1) % len(poly)]
                    edges.add((min(a, b), max(a, b)))
            for (a, b) in sorted(edges):
                all_lines.append((pos[a], pos[b], wire[0], wire[1]))
    all_lines += lines
    for (pa, pb, color, width) in all_lines:
        (sa, sb), (da, db) = cam.project(np.array([pa, pb]))
        m, s = capsule(i, j, sa, sb, width / 2)
        dl = 1.0 / ((1 - s) / da + s / db)
        vis = m & (dl <= depth * (1 + bias))
        img = np.where(vis[..., None], np.array(color, float), img)
    for (p, color, radius) in points:
        (sp,), (dp,) = cam.project(np.array([p]))
        m = (i - sp[0]) ** 2 + (j - sp[1]) ** 2 <= radius * radius
        vis = m & (dp <= depth * (1 + bias))
        img = np.where(vis[..., None], np.array(color, float), img)
    return to8(img)


def stable_render(fn, eps=0.01):
    base = fn(0.0, 0.0)
    unstable = np.zeros(base.shape[:2], bool)
    for (dx, dy) in ((eps, 0), (-eps, 0), (0, eps), (0, -eps)):
        other = fn(dx, dy)
        unstable |= np.any(np.abs(other.astype(int) - base.astype(int)) > 2, axis=-1)
    return base, unstable


def save(name, img, unstable):
    rgba = np.concatenate([img, np.full(img.shape[:2] + (1,), 255, np.uint8)], -1)
    Image.fromarray(rgba, "RGBA").save(os.path.join(OUT, name + ".png"))
    Image.fromarray((unstable * 255).astype(np.uint8), "L").save(os.path.join(OUT, name + ".unstable.png"))
    print(f"{name}: {unstable.sum()} unstable pixels of {unstable.size}")


def unit_cube():
    pos = np.array([[x, y, z] for (x, y, z) in [
        (0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]], float) - 0.5
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (0, 4, 7, 3), (1, 2, 6, 5)]
    return pos, quads


def uv_sphere(radius, segments, rings):
    """Same construction as the Rust test's `uv_sphere` (poles, then rings top to bottom)."""
    pos = [(0.0, radius, 0.0)]
    for r in range(1, rings):
        phi = math.pi * r / rings
        for s in range(segments):
            th = 2 * math.pi * s / segments
            pos.append((radius * math.sin(phi) * math.cos(th), radius * math.cos(phi),
                        -radius * math.sin(phi) * math.sin(th)))
    pos.append((0.0, -radius, 0.0))
    south = len(pos) - 1
    ring = lambda r, s: 1 + (r - 1) * segments + (s % segments)
    polys = []
    for s in range(segments):
        polys.append((0, ring(1, s), ring(1, s + 1)))
    for r in range(1, rings - 1):
        for s in range(segments):
            polys.append((ring(r, s), ring(r + 1, s), ring(r + 1, s + 1), ring(r, s + 1)))
    for s in range(segments):
        polys.append((south, ring(rings - 1, s + 1), ring(rings - 1, s)))
    return np.array(pos), polys


def lattice_points():
    pts = []
    for a in range(3):
        for b in range(3):
            for c in range(3):
                x, y, z = (a - 1) * 0.8, (b - 1) * 0.8, (c - 1) * 0.8
                tw = 0.25 * y  # a twist about Y that grows with height
                pts.append((x * math.cos(tw) - z * math.sin(tw), y, x * math.sin(tw) + z * math.cos(tw)))
    return pts


def lattice_lines(pts, color, width):
    idx = lambda a, b, c: (a * 3 + b) * 3 + c
    out = []
    for a in range(3):
        for b in range(3):
            for c in range(3):
                if a + 1 < 3:
                    out.append((pts[idx(a, b, c)], pts[idx(a + 1, b, c)], color, width))
                if b + 1 < 3:
                    out.append((pts[idx(a, b, c)], pts[idx(a, b + 1, c)], color, width))
                if c + 1 < 3:
                    out.append((pts[idx(a, b, c)], pts[idx(a, b, c + 1)], color, width))
    return out


def srgb_color(c):
    # Line colours go sRGB -> linear -> (no lighting) -> sRGB: the identity up to rounding.
    return tuple(float(v) for v in linear_to_srgb(srgb_to_linear(np.array(c))))


def strokes2d(dx, dy):
    W = H = 64
    i, j = np.meshgrid(np.arange(W) + 0.5 + dx, np.arange(H) + 0.5 + dy)
    img = np.ones((H, W, 3))
    # 1. filled rectangle (4, 4) size (20, 12), colour (0.2, 0.4, 0.9)
    m = (i >= 4) & (i <= 24) & (j >= 4) & (j <= 16)
    img[m] = (0.2, 0.4, 0.9)
    # 2. filled circle centre (46.3, 14.7), r 10.4, colour (0.9, 0.3, 0.2)
    m = (i - 46.3) ** 2 + (j - 14.7) ** 2 <= 10.4 ** 2
    img[m] = (0.9, 0.3, 0.2)
    # 3. even-odd pentagram centre (16, 44) radius 13: the inner pentagon is a hole
    star = [(16 + 13 * math.sin(2 * math.pi * 2 * k / 5), 44 - 13 * math.cos(2 * math.pi * 2 * k / 5))
            for k in range(5)]
    inside = np.zeros_like(i, bool)
    for k in range(5):
        (x1, y1), (x2, y2) = star[k], star[(k + 1) % 5]
        cross = ((y1 > j) != (y2 > j)) & (i < (x2 - x1) * (j - y1) / (y2 - y1 + 1e-300) + x1)
        inside ^= cross
    img[inside] = (0.1, 0.6, 0.3)
    # 4. round-capped, round-joined polyline width 3.2, colour (0.1, 0.1, 0.1)
    pl = [(34.2, 56.3), (44.6, 36.1), (52.3, 52.7), (60.1, 30.4)]
    m = np.zeros_like(i, bool)
    for k in range(len(pl) - 1):
        mk, _ = capsule(i, j, np.array(pl[k]), np.array(pl[k + 1]), 1.6)
        m |= mk
    img[m] = (0.1, 0.1, 0.1)
    # 5. cubic Bezier stroke, round caps, width 2.4, colour (0.6, 0.2, 0.7)
    p0, p1, p2, p3 = map(np.array, [(3.3, 30.2), (20.1, 20.4), (40.7, 40.3), (61.2, 25.6)])
    ts = np.linspace(0, 1, 4001)[:, None]
    curve = ((1 - ts) ** 3) * p0 + 3 * ((1 - ts) ** 2) * ts * p1 + 3 * (1 - ts) * ts * ts * p2 + ts ** 3 * p3
    m = np.zeros_like(i, bool)
    for k in range(len(curve) - 1):
        mk, _ = capsule(i, j, curve[k], curve[k + 1], 1.2)
        m |= mk
    img[m] = (0.6, 0.2, 0.7)
    return to8(img)


def main():
    os.makedirs(OUT, exist_ok=True)
    bg = np.array((0.2, 0.2, 0.25))
    # Shaded cube.
    cam = Cam((1.8, 1.4, 2.6), (0, 0, 0))
    cube = unit_cube()
    base, un = stable_render(lambda dx, dy: render3d(
        cam, [(cube[0], cube[1], (0.8, 0.5, 0.3), None)], [], [], bg, dx=dx, dy=dy))
    save("shaded_cube", base, un)
    # Wireframe over flat shading on a UV sphere (12 segments, 8 rings).
    cam = Cam((0.0, 0.8, 3.5), (0, 0, 0))
    sph = uv_sphere(1.0, 12, 8)
    wire = (srgb_color((0.05, 0.05, 0.05)), 1.0)
    base, un = stable_render(lambda dx, dy: render3d(
        cam, [(sph[0], sph[1], (0.5, 0.7, 0.9), wire)], [], [], bg, dx=dx, dy=dy))
    save("wire_sphere", base, un)
    # Lattice cage (twisted 3x3x3) around a cube half its size, with control points.
    cam = Cam((2.2, 1.6, 3.0), (0, 0, 0))
    pos = cube[0] * 0.9
    pts = lattice_points()
    lines = lattice_lines(pts, srgb_color((0.2, 0.9, 0.3)), 1.0)
    points = [(p, srgb_color((1.0, 0.9, 0.1)), 1.6) for p in pts]
    base, un = stable_render(lambda dx, dy: render3d(
        cam, [(pos, cube[1], (0.7, 0.7, 0.7), None)], lines, points, bg, dx=dx, dy=dy))
    save("lattice_cage", base, un)
    # 2D strokes and fills (non-antialiased).
    # tiny-skia snaps edges to 1/64 px and flattens curves into line segments, so the 2D
    # reference marks pixels within 1/4 px of an edge (measured: tiny-skia's non-antialiased
    # circle lies up to ~0.15 px inside the true one) (a 2D shape's outline, not a ray hit).
    base, un = stable_render(strokes2d, eps=0.25)
    save("strokes_2d", base, un)


if __name__ == "__main__":
    sys.exit(main())
