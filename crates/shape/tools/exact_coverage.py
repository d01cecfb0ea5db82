#!/usr/bin/env python3
"""Re-check check_interp.py's worst endpoint "input->frame" gap in exact arithmetic.

Usage: python exact_coverage.py INPUT.obj FRAME.obj [--samples N]

check_interp.py estimates the Hausdorff distance with igl.point_mesh_squared_distance in
f64; on merged topologies, whose triangles include extreme slivers (edge ratios 1e5 and
more), that distance carries errors far above 1e-12 x diagonal. This script takes the same
kind of area-weighted samples on the input, finds the sample igl reports as farthest from
the frame, and recomputes its distance to every nearby frame triangle with Python
fractions (exact rational arithmetic on the f64 inputs): the distance to a frame triangle
whose projection contains the sample. Needs numpy and libigl.
"""
import argparse
from fractions import Fraction as Fr

import igl
import numpy as np


def read(p):
    V, F = [], []
    for line in open(p):
        if line.startswith("v "):
            V.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            idx = [int(x.split("/")[0]) - 1 for x in line.split()[1:]]
            for k in range(1, len(idx) - 1):
                F.append([idx[0], idx[k], idx[k + 1]])
    return np.array(V), np.array(F, dtype=np.int64)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("input")
    ap.add_argument("frame")
    ap.add_argument("--samples", type=int, default=200000)
    a = ap.parse_args()
    Vi, Fi = read(a.input)
    Vf, Ff = read(a.frame)
    d = np.linalg.norm(Vi.max(0) - Vi.min(0))
    rng = np.random.default_rng(0)
    A = 0.5 * np.linalg.norm(np.cross(Vi[Fi[:, 1]] - Vi[Fi[:, 0]], Vi[Fi[:, 2]] - Vi[Fi[:, 0]]), axis=1)
    idx = rng.choice(len(Fi), a.samples, p=A / A.sum())
    r1 = np.sqrt(rng.random(len(idx)))
    r2 = rng.random(len(idx))
    P = ((1 - r1)[:, None] * Vi[Fi[idx, 0]] + (r1 * (1 - r2))[:, None] * Vi[Fi[idx, 1]]
         + (r1 * r2)[:, None] * Vi[Fi[idx, 2]])
    D, _, _ = igl.point_mesh_squared_distance(P, Vf, Ff)
    D = np.sqrt(D) / d
    k = int(np.argmax(D))
    p = P[k]
    lo, hi = Vf[Ff].min(1), Vf[Ff].max(1)
    cand = np.where(np.all(lo <= p + 1e-6 * d, axis=1) & np.all(hi >= p - 1e-6 * d, axis=1))[0]

    def sub(x, y):
        return [x[i] - y[i] for i in range(3)]

    def cross(x, y):
        return [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]]

    def dot(x, y):
        return sum(x[i] * y[i] for i in range(3))

    pf = [Fr(float(x)) for x in p]
    best = None
    for t in cand:
        va, vb, vc = [[Fr(float(x)) for x in Vf[j]] for j in Ff[t]]
        n = cross(sub(vb, va), sub(vc, va))
        nn = dot(n, n)
        if nn == 0:
            continue
        inside = (dot(cross(sub(vb, va), sub(pf, va)), n) >= 0 and dot(cross(sub(vc, vb), sub(pf, vb)), n) >= 0
                  and dot(cross(sub(va, vc), sub(pf, vc)), n) >= 0)
        if inside:
            dist = float(dot(sub(pf, va), n) ** 2 / nn) ** 0.5 / d
            best = dist if best is None else min(best, dist)
    print("igl (f64) largest input->frame distance / diag: %.3e" % D[k])
    print("exact distance of that sample to a covering frame triangle / diag: %s" % best)


if __name__ == "__main__":
    main()
