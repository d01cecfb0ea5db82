#!/usr/bin/env python3
"""Bad input on `inbetween deform` and `inbetween morph`: every case must fail (or, where noted,
succeed with a warning) with a clear message naming the file or field, a non-zero exit that is
not a panic (101), and no output file left behind.

  /work/.venv-anchors/bin/python benches/peers/cli_bad_input.py --bin /tmp/target-h4/release/inbetween
      [--work /tmp/cli-bad]

Prints one line per case (exit code, first line of stderr) and exits 1 if any case misbehaves.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

import numpy as np
from PIL import Image

CUBE = """v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
"""


def lat(**kw):
    d = {"type": "lattice", "resolution": [2, 2, 2]}
    d.update(kw)
    return {"stages": [d]}


def deform_cases():
    """(name, spec text or object, mesh text or None, expected words in stderr, ok_exit)."""
    S = []
    S.append(("json truncated", '{"stages": [{"type": "lattice", "resolution": [2, 2', None, ["spec.json", "JSON"]))
    S.append(("json NaN literal", '{"stages": [{"type": "pull", "seeds": [0], "move": [0, NaN, 0], "radius": 1}]}',
              None, ["spec.json"]))
    S.append(("json overflow number", '{"stages": [{"type": "pull", "seeds": [0], "move": [0, 1e999, 0], "radius": 1}]}',
              None, ["spec.json"]))
    S.append(("not an object", "[1, 2, 3]", None, ["stages"]))
    S.append(("no type", {"stages": [{"resolution": [2, 2, 2]}]}, None, ["stages[0]", "type"]))
    S.append(("unknown type", {"stages": [{"type": "warp"}]}, None, ["stages[0]", "type"]))
    S.append(("unknown field", lat(resolutoin=[2, 2, 2]), None, ["stages[0]", "resolutoin"]))
    S.append(("resolution 0", lat(resolution=[3, 0, 2]), None, ["resolution[1]"]))
    S.append(("resolution negative", lat(resolution=[3, -2, 2]), None, ["resolution[1]"]))
    S.append(("resolution float", lat(resolution=[2.5, 2, 2]), None, ["stages[0]"]))
    S.append(("resolution two values", lat(resolution=[2, 2]), None, ["stages[0]"]))
    S.append(("resolution huge", lat(resolution=[100000, 100000, 100000]), None, ["resolution"]))
    S.append(("zero-size box", lat(origin=[0, 0, 0], size=[1, 0, 1]), None, ["size[1]"]))
    S.append(("origin without size", lat(origin=[0, 0, 0]), None, ["size"]))
    S.append(("huge size", lat(origin=[0, 0, 0], size=[1e308, 1e308, 1e308]), None, ["size"]))
    S.append(("padding -0.5", lat(fit={"padding": -0.5}), None, ["padding"]))
    S.append(("index out of range", lat(displacements=[{"index": [0, 0, 5], "delta": [0, 0, 1]}]), None,
              ["displacements[0].index[2]"]))
    S.append(("overflowing result", lat(displacements=[{"index": [0, 0, 1], "delta": [0, 0, 1e10]}],
                                        strength=1e300, units="normalized"), None, ["stages[0]", "non-finite"]))
    S.append(("negative size (mirrored box, ok)", lat(origin=[1, 1, 1], size=[-1, -1, -1]), None, [], True))
    S.append(("bad basis", lat(basis="cubic"), None, ["basis"]))
    S.append(("bad units", lat(units="inch"), None, ["units"]))
    S.append(("bad outside_policy", lat(outside_policy="wrap"), None, ["outside_policy"]))
    S.append(("weights wrong length", lat(weights=[1, 1]), None, ["weights"]))
    S.append(("random seed negative", lat(random={"seed": -1, "amplitude": 0.1}), None, ["seed"]))
    S.append(("simple unknown mode", {"stages": [{"type": "simple_deform", "mode": "wiggle", "angle": 3}]}, None,
              ["mode"]))
    S.append(("simple no angle", {"stages": [{"type": "simple_deform", "mode": "twist"}]}, None, ["angle"]))
    S.append(("simple bad axis", {"stages": [{"type": "simple_deform", "mode": "twist", "angle": 3, "axis": "W"}]},
              None, ["axis"]))
    S.append(("simple bad lock", {"stages": [{"type": "simple_deform", "mode": "twist", "angle": 3, "lock": ["Q"]}]},
              None, ["lock[0]"]))
    S.append(("simple angle not a number", {"stages": [{"type": "simple_deform", "mode": "twist", "angle": "90"}]},
              None, ["angle"]))
    S.append(("simple limits reversed", {"stages": [{"type": "simple_deform", "mode": "bend", "angle": 30,
                                                     "limits": [0.8, 0.2]}]}, None, [], True))
    S.append(("pull seed out of range", {"stages": [{"type": "pull", "seeds": [3, 99], "move": [0, 0, 1],
                                                     "radius": 1}]}, None, ["seeds[1]"]))
    S.append(("pull seed negative", {"stages": [{"type": "pull", "seeds": [-1], "move": [0, 0, 1], "radius": 1}]},
              None, ["seeds[0]"]))
    S.append(("pull no seeds", {"stages": [{"type": "pull", "seeds": [], "move": [0, 0, 1], "radius": 1}]},
              None, ["seed"]))
    S.append(("pull radius 0", {"stages": [{"type": "pull", "seeds": [0], "move": [0, 0, 1], "radius": 0}]},
              None, ["radius"]))
    S.append(("pull radius missing", {"stages": [{"type": "pull", "seeds": [0], "move": [0, 0, 1]}]}, None,
              ["radius"]))
    S.append(("pull bad falloff", {"stages": [{"type": "pull", "seeds": [0], "move": [0, 0, 1], "radius": 1,
                                               "falloff": "gauss"}]}, None, ["falloff"]))
    S.append(("pull bad metric", {"stages": [{"type": "pull", "seeds": [0], "move": [0, 0, 1], "radius": 1,
                                              "metric": "manhattan"}]}, None, ["metric"]))
    S.append(("pull move not numbers", {"stages": [{"type": "pull", "seeds": [0], "move": [0, "up", 0],
                                                    "radius": 1}]}, None, ["move"]))
    S.append(("mesh face index out of range", lat(), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", ["in.obj"]))
    S.append(("mesh garbage", lat(), "v 0 0 zero\n", ["in.obj"]))
    S.append(("mesh empty", lat(), "", ["in.obj"]))
    S.append(("mesh NaN vertex", lat(), "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", ["in.obj"]))
    return S


def morph_images(d, wa=40, ha=30, wb=40, hb=30):
    rng = np.random.default_rng(0)
    Image.fromarray(rng.integers(0, 256, (ha, wa, 3), dtype=np.uint8)).save(os.path.join(d, "A.png"))
    Image.fromarray(rng.integers(0, 256, (hb, wb, 3), dtype=np.uint8)).save(os.path.join(d, "B.png"))


def grid(w, h, nx, ny):
    xs = np.linspace(0, w - 1, nx)
    ys = np.linspace(0, h - 1, ny)
    return np.stack(np.meshgrid(xs, ys), axis=-1).tolist()


def morph_cases():
    """(name, flag, spec, images (wb, hb), extra args, expected words, ok_exit)."""
    good = {"pairs": [{"src": [[5, 5], [30, 5]], "dst": [[6, 8], [31, 6]]}]}
    g = grid(40, 30, 4, 3)
    fold = [row[:] for row in g]
    fold[1][1], fold[1][2] = fold[1][2], fold[1][1]
    C = []
    C.append(("json truncated", "--lines", '{"pairs": [{"src": [[5, 5], [30', (40, 30), [], ["lines.json"]))
    C.append(("json overflow", "--lines", '{"pairs": [{"src": [[5, 1e999], [30, 5]], "dst": [[6, 8], [31, 6]]}]}',
              (40, 30), [], ["lines.json"]))
    C.append(("no pairs", "--lines", {"a": 1}, (40, 30), [], ["lines.json"]))
    C.append(("line with one point", "--lines", {"pairs": [{"src": [[5, 5]], "dst": [[6, 8], [31, 6]]}]}, (40, 30),
              [], ["lines.json"]))
    C.append(("zero-length line (warn)", "--lines", {"pairs": [{"src": [[5, 5], [5, 5]], "dst": [[6, 8], [31, 6]]},
                                                              good["pairs"][0]]}, (40, 30), [], ["zero"], True))
    C.append(("only zero-length lines", "--lines", {"pairs": [{"src": [[5, 5], [5, 5]], "dst": [[6, 8], [6, 8]]}]},
              (40, 30), [], ["zero"], True))
    C.append(("crossing lines (ok)", "--lines", {"pairs": [{"src": [[5, 5], [30, 25]], "dst": [[5, 5], [30, 25]]},
                                                          {"src": [[5, 25], [30, 5]], "dst": [[5, 25], [30, 5]]}]},
              (40, 30), [], [], True))
    C.append(("negative b", "--lines", dict(good, b=-1), (40, 30), [], ["b"]))
    C.append(("a negative", "--lines", dict(good, a=-1), (40, 30), [], ["a"]))
    C.append(("bad interpolation", "--lines", dict(good, interpolation="spline"), (40, 30), [], ["interpolation"]))
    C.append(("supersample 0", "--lines", good, (40, 30), ["--supersample", "0"], ["--supersample"]))
    C.append(("t out of range", "--lines", good, (40, 30), ["--t", "1.5"], ["--t"]))
    C.append(("t NaN", "--lines", good, (40, 30), ["--t", "nan"], ["--t"]))
    C.append(("images of different sizes", "--lines", good, (41, 30), [], ["B.png", "41×30"]))
    C.append(("mesh shapes differ", "--mesh", {"src_mesh": g, "dst_mesh": grid(40, 30, 3, 3)}, (40, 30), [],
              ["mesh.json"]))
    C.append(("mesh ragged rows", "--mesh", {"src_mesh": [g[0], g[1][:2], g[2]], "dst_mesh": g}, (40, 30), [],
              ["mesh.json"]))
    C.append(("mesh 1 row", "--mesh", {"src_mesh": [g[0]], "dst_mesh": [g[0]]}, (40, 30), [], ["mesh.json"]))
    C.append(("mesh folds", "--mesh", {"src_mesh": fold, "dst_mesh": g}, (40, 30), [], ["fold"], True))
    C.append(("mesh point not a pair", "--mesh", {"src_mesh": [[[0, 0, 0]]], "dst_mesh": g}, (40, 30), [],
              ["mesh.json"]))
    C.append(("lines given to --mesh", "--mesh", good, (40, 30), [], ["mesh.json"]))
    C.append(("missing image", "--lines", good, None, [], ["A.png"]))
    C.append(("corrupt image", "--lines", good, "corrupt", [], ["A.png"]))
    return C


def run_case(binp, cmd, out_path, words, ok_exit):
    r = subprocess.run([binp, *cmd], capture_output=True, text=True, timeout=120)
    err = r.stderr.strip()
    problems = []
    if r.returncode == 101 or "panicked" in err:
        problems.append("PANIC")
    if ok_exit:
        if r.returncode != 0:
            problems.append("exit %d (expected success)" % r.returncode)
    else:
        if r.returncode == 0:
            problems.append("exit 0")
        if os.path.exists(out_path):
            problems.append("output file left")
    for w in words:
        if w.lower() not in err.lower():
            problems.append("message lacks %r" % w)
    return r.returncode, err.splitlines()[0] if err else "", problems


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", default="/tmp/cli-bad")
    a = ap.parse_args()
    bad = 0
    for c in deform_cases():
        name, spec, mesh, words = c[:4]
        ok_exit = len(c) > 4 and c[4]
        d = os.path.join(a.work, "deform")
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        with open(os.path.join(d, "in.obj"), "w") as fh:
            fh.write(CUBE if mesh is None else mesh)
        with open(os.path.join(d, "spec.json"), "w") as fh:
            fh.write(spec if isinstance(spec, str) else json.dumps(spec))
        out = os.path.join(d, "out.obj")
        rc, first, probs = run_case(a.bin, ["deform", os.path.join(d, "in.obj"), "--spec",
                                            os.path.join(d, "spec.json"), "-o", out], out, words, ok_exit)
        bad += bool(probs)
        print("deform %-32s exit %3d %-5s %s%s" % (name, rc, "ok" if not probs else "BAD", first[:150],
                                                    "" if not probs else "  <- " + "; ".join(probs)))
    for name, flag, spec, img, extra, words, *rest in morph_cases():
        ok_exit = bool(rest and rest[0])
        d = os.path.join(a.work, "morph")
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        if img == "corrupt":
            morph_images(d)
            with open(os.path.join(d, "A.png"), "wb") as fh:
                fh.write(b"\x89PNG\r\n\x1a\nnot really")
        elif img is not None:
            morph_images(d, 40, 30, *img)
        sp = os.path.join(d, "mesh.json" if flag == "--mesh" else "lines.json")
        with open(sp, "w") as fh:
            fh.write(spec if isinstance(spec, str) else json.dumps(spec))
        out = os.path.join(d, "one.png")
        t = [] if "--t" in extra else ["--t", "0.5"]
        rc, first, probs = run_case(a.bin, ["morph", os.path.join(d, "A.png"), os.path.join(d, "B.png"), flag, sp,
                                            *t, *extra, "-o", out], out, words, ok_exit)
        bad += bool(probs)
        print("morph  %-32s exit %3d %-5s %s%s" % (name, rc, "ok" if not probs else "BAD", first[:150],
                                                    "" if not probs else "  <- " + "; ".join(probs)))
    print("%d misbehaving case(s)" % bad)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
