#!/usr/bin/env python3
"""Randomised sweep of `inbetween morph` against the reference scripts on fresh images, lines
and grids (issue #7's "on images and lines you do not have").

  /work/.venv-anchors/bin/python benches/peers/morph_sweep.py \
      --bin /tmp/target-h4/release/inbetween [--kinds lines,mesh,ends] [--cases 60] [--seed 1]
      [--work /tmp/morph-sweep]

  lines  beier_neely_ref.py: random image pairs (17-181 px a side, odd sizes, RGB, RGBA or grey),
         1-12 random line pairs, a, b, p global or per line, endpoint or centre interpolation,
         supersampling 1-3, a random t.
  mesh   mesh_warp_ref.py: random non-folding grids from 2x2 to 16x16 (non-square), border
         vertices on the image border, interior ones jittered by up to 0.3 of a cell, linear or
         box filter, a random t.
  ends   t = 0 and t = 1 with lines and with a mesh: the output must equal A and B bit for bit.
The bar is >= 50 dB PSNR and |delta| <= 1 on >= 99.9 % of the pixels (RGB; the references read
RGB only). Failing cases are kept under --work/fail_<kind>_<n>/. Exit status 1 on a failure.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
from PIL import Image, ImageDraw, ImageFilter

REF = "/work/shared/anchors/morph"
PY = sys.executable


def random_image(rng, w, h, mode):
    """Smooth gradients, shapes and a little noise (so warps show)."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    img = np.zeros((h, w, 3))
    for c in range(3):
        fx, fy = rng.uniform(0.5, 4, 2) * 2 * math.pi
        ph = rng.uniform(0, 2 * math.pi, 2)
        img[..., c] = 127 + 80 * np.sin(fx * xx / w + ph[0]) * np.cos(fy * yy / h + ph[1])
    im = Image.fromarray(np.clip(img, 0, 255).astype(np.uint8))
    d = ImageDraw.Draw(im)
    for _ in range(int(rng.integers(3, 12))):
        x0, x1 = sorted(rng.integers(0, w, 2))
        y0, y1 = sorted(rng.integers(0, h, 2))
        col = tuple(int(v) for v in rng.integers(0, 256, 3))
        (d.ellipse if rng.random() < 0.5 else d.rectangle)([int(x0), int(y0), int(x1), int(y1)], fill=col)
    if rng.random() < 0.5:
        im = im.filter(ImageFilter.GaussianBlur(float(rng.uniform(0.5, 2))))
    arr = np.asarray(im).astype(np.float64) + rng.normal(0, 4, (h, w, 3))
    arr = np.clip(np.rint(arr), 0, 255).astype(np.uint8)
    if mode == "L":
        return Image.fromarray(arr).convert("L")
    if mode == "RGBA":
        alpha = np.clip(255 * (0.3 + 0.7 * xx / max(w - 1, 1)), 0, 255).astype(np.uint8)
        return Image.fromarray(np.dstack([arr, alpha]), "RGBA")
    return Image.fromarray(arr)


def random_lines(rng, w, h):
    n = int(rng.integers(1, 13))
    pairs = []
    for _ in range(n):
        while True:
            p = rng.uniform([0, 0], [w - 1, h - 1], (2, 2))
            if np.hypot(*(p[1] - p[0])) > 3:
                break
        q = p + rng.normal(0, 0.08 * max(w, h), (2, 2))
        if np.hypot(*(q[1] - q[0])) < 3:
            q = p + 1.0
        pr = {"src": p.round(3).tolist(), "dst": q.round(3).tolist()}
        if rng.random() < 0.2:
            pr[str(rng.choice(["a", "b", "p"]))] = float(rng.uniform(0.2, 2.0))
        pairs.append(pr)
    return pairs


def random_grid(rng, w, h, nx, ny, jitter):
    xs = np.linspace(0, w - 1, nx)
    ys = np.linspace(0, h - 1, ny)
    g = np.stack(np.meshgrid(xs, ys), axis=-1)  # (ny, nx, 2)
    cw, ch = (w - 1) / (nx - 1), (h - 1) / (ny - 1)
    j = rng.uniform(-jitter, jitter, g.shape) * np.array([cw, ch])
    g[1:-1, 1:-1] += j[1:-1, 1:-1]
    # border vertices slide along their border
    g[0, 1:-1, 0] += j[0, 1:-1, 0]
    g[-1, 1:-1, 0] += j[-1, 1:-1, 0]
    g[1:-1, 0, 1] += j[1:-1, 0, 1]
    g[1:-1, -1, 1] += j[1:-1, -1, 1]
    return g.round(3)


def load(path):
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64)


def compare(a, b):
    d = np.abs(a - b)
    mse = float((d ** 2).mean())
    psnr = math.inf if mse == 0 else 10 * math.log10(255 ** 2 / mse)
    return psnr, float((d <= 1).mean()), float(d.max())


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    return r.returncode, (r.stderr or "").strip()


def make_pair(rng, d):
    w, h = int(rng.integers(17, 182)), int(rng.integers(17, 182))
    mode = str(rng.choice(["RGB", "RGB", "RGBA", "L"]))
    pa, pb = os.path.join(d, "A.png"), os.path.join(d, "B.png")
    random_image(rng, w, h, mode).save(pa)
    random_image(rng, w, h, mode).save(pb)
    return w, h, mode, pa, pb


def case_lines(rng, d, binp, t=None):
    w, h, mode, pa, pb = make_pair(rng, d)
    spec = {"width": w, "height": h, "a": float(rng.choice([0.1, 0.5, 1.0, 2.0, rng.uniform(0.01, 5)])),
            "b": float(rng.choice([0.0, 1.0, 2.0, rng.uniform(0, 2.5)])),
            "p": float(rng.choice([0.0, 0.5, 1.0, rng.uniform(0, 1)])),
            "interpolation": str(rng.choice(["endpoints", "center"])),
            "pairs": random_lines(rng, w, h)}
    sp = os.path.join(d, "lines.json")
    with open(sp, "w") as fh:
        json.dump(spec, fh)
    t = float(rng.uniform(0, 1)) if t is None else t
    ss = int(rng.choice([1, 1, 2, 3]))
    desc = dict(w=w, h=h, mode=mode, t=t, ss=ss, lines=len(spec["pairs"]), a=spec["a"], b=spec["b"],
                p=spec["p"], interp=spec["interpolation"])
    return pa, pb, sp, t, ["--supersample", str(ss)], [REF + "/beier_neely_ref.py", "--supersample", str(ss)], \
        ["--lines", sp], desc


def case_mesh(rng, d, binp, t=None):
    w, h, mode, pa, pb = make_pair(rng, d)
    nx, ny = int(rng.integers(2, 17)), int(rng.integers(2, 17))
    if rng.random() < 0.3:
        ny = nx
    jit = float(rng.uniform(0, 0.3))
    spec = {"width": w, "height": h, "src_mesh": random_grid(rng, w, h, nx, ny, jit).tolist(),
            "dst_mesh": random_grid(rng, w, h, nx, ny, jit).tolist(),
            "filter": str(rng.choice(["linear", "box"]))}
    sp = os.path.join(d, "mesh.json")
    with open(sp, "w") as fh:
        json.dump(spec, fh)
    t = float(rng.uniform(0, 1)) if t is None else t
    desc = dict(w=w, h=h, mode=mode, t=t, grid=[nx, ny], jitter=jit, filter=spec["filter"])
    return pa, pb, sp, t, [], [REF + "/mesh_warp_ref.py"], ["--mesh", sp], desc


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--kinds", default="lines,mesh,ends")
    ap.add_argument("--cases", type=int, default=60)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--work", default="/tmp/morph-sweep")
    a = ap.parse_args()
    summary = {}
    failed = 0
    for kind in a.kinds.split(","):
        rng = np.random.default_rng([a.seed, ["lines", "mesh", "ends"].index(kind)])
        worst_psnr, worst_frac, nfail = math.inf, 1.0, 0
        for n in range(a.cases):
            d = os.path.join(a.work, "cur")
            shutil.rmtree(d, ignore_errors=True)
            os.makedirs(d)
            msg = ""
            if kind == "ends":
                maker = case_lines if n % 2 == 0 else case_mesh
                t = float(n // 2 % 2)
                pa, pb, sp, t, flags, _, sel, desc = maker(rng, d, a.bin, t)
                out = os.path.join(d, "ours.png")
                rc, err = run([a.bin, "morph", pa, pb, *sel, "--t", repr(t), "-o", out, "-q", *flags])
                if rc != 0:
                    ok, msg = False, err
                else:
                    want = Image.open(pa if t == 0 else pb)
                    got = Image.open(out)
                    wa = np.asarray(want.convert("RGBA"))
                    ga = np.asarray(got.convert("RGBA"))
                    ok = wa.shape == ga.shape and bool((wa == ga).all())
                    if not ok:
                        msg = "differs from %s in %d values (modes %s -> %s)" % (
                            "A" if t == 0 else "B", int((wa != ga).sum()) if wa.shape == ga.shape else -1,
                            want.mode, got.mode)
                psnr, frac = (math.inf, 1.0) if ok else (0.0, 0.0)
            else:
                pa, pb, sp, t, flags, ref, sel, desc = (case_lines if kind == "lines" else case_mesh)(rng, d, a.bin)
                rc, err = run([PY, ref[0], pa, pb, sp, "--out", d, "--t", repr(t), "--quiet", *ref[1:]])
                if rc != 0:
                    print("reference failed:", err[-300:], file=sys.stderr)
                    continue
                out = os.path.join(d, "ours.png")
                rc, err = run([a.bin, "morph", pa, pb, *sel, "--t", repr(t), "-o", out, "-q", *flags])
                if rc != 0:
                    psnr, frac, dmax, msg = 0.0, 0.0, math.inf, err
                else:
                    psnr, frac, dmax = compare(load(out), load(os.path.join(d, "morph_0000.png")))
                ok = psnr >= 50 and frac >= 0.999
                desc["max_delta"] = dmax
            worst_psnr, worst_frac = min(worst_psnr, psnr), min(worst_frac, frac)
            if not ok:
                nfail += 1
                keep = os.path.join(a.work, "fail_%s_%d" % (kind, n))
                shutil.rmtree(keep, ignore_errors=True)
                shutil.copytree(d, keep)
                with open(os.path.join(keep, "README"), "w") as fh:
                    fh.write(json.dumps({"kind": kind, "psnr": psnr, "frac_le1": frac, "desc": desc,
                                         "cli_error": msg}) + "\n")
            print("%-6s %3d %s psnr %.2f frac %.5f %s %s" % (kind, n, json.dumps(desc), psnr, frac,
                                                             "ok" if ok else "FAIL", msg[:200]), flush=True)
        summary[kind] = {"cases": a.cases, "failures": nfail, "worst_psnr_db": worst_psnr,
                         "worst_frac_le1": worst_frac}
        failed += nfail
    print(json.dumps(summary, indent=1))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
