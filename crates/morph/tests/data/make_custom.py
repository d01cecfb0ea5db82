#!/usr/bin/env python3
"""Writes the test inputs that are not from make_inputs.py: random line pairs with per-line
weights, a key-framed line sequence, a random mesh pair, a key-framed mesh sequence and a
dissolve-delay map. Deterministic (fixed seed)."""
import json, sys
import numpy as np
from PIL import Image

here = sys.argv[1]
rng = np.random.default_rng(20240607)
W = H = 96

def rand_line():
    p = rng.uniform(8, 88, 2)
    ang = rng.uniform(0, 2 * np.pi)
    ln = rng.uniform(10, 30)
    q = p + ln * np.array([np.cos(ang), np.sin(ang)])
    return [[round(float(v), 3) for v in p], [round(float(v), 3) for v in q]]

def jitter(line, s):
    return [[round(c + float(rng.normal(0, s)), 3) for c in pt] for pt in line]

pairs = []
for k in range(8):
    src = rand_line()
    dst = jitter(src, 4.0)
    pr = {"src": src, "dst": dst}
    if k % 3 == 1:
        pr.update({"a": 0.5, "b": 1.5, "p": 0.25})
    elif k % 3 == 2:
        pr.update({"a": 2.0, "b": 1.0})
    pairs.append(pr)
json.dump({"width": W, "height": H, "a": 1.0, "b": 2.0, "p": 0.5, "t": 0.5,
           "interpolation": "endpoints", "pairs": pairs},
          open(here + "/lines_custom_96x96.json", "w"), indent=1)

base = [rand_line() for _ in range(5)]
keys = []
for f in (0, 1, 3):
    keys.append({"frame": f, "pairs": [{"src": jitter(l, 2.0), "dst": jitter(l, 5.0)} for l in base]})
json.dump({"width": W, "height": H, "a": 1.0, "b": 2.0, "p": 0.5, "keys": keys},
          open(here + "/lines_keys_96x96.json", "w"), indent=1)

def grid(nx, ny):
    g = np.zeros((ny, nx, 2))
    for i in range(ny):
        for j in range(nx):
            g[i, j] = [j * (W - 1) / (nx - 1), i * (H - 1) / (ny - 1)]
    return g

def perturb(g, s):
    g = g.copy()
    g[1:-1, 1:-1] += rng.uniform(-s, s, g[1:-1, 1:-1].shape)
    return np.round(g, 3)

g = grid(5, 4)
json.dump({"width": W, "height": H, "src_mesh": perturb(g, 5).tolist(), "dst_mesh": perturb(g, 5).tolist()},
          open(here + "/mesh_custom_96x96.json", "w"), indent=1)
mk = []
for f in (0, 2):
    mk.append({"frame": f, "src_mesh": perturb(g, 4).tolist(), "dst_mesh": perturb(g, 4).tolist()})
json.dump({"width": W, "height": H, "keys": mk}, open(here + "/mesh_keys_96x96.json", "w"), indent=1)

x = np.linspace(0, 255, W)
delay = np.tile(x, (H, 1)).astype(np.uint8)
Image.fromarray(delay, "L").save(here + "/delay_96x96.png")
