"""Writes glTF animation test files and their reference values (spec formulas, via
anchors/curves/gltf_ref.py) for crates/curves (gltf_anim tests).

    python make_gltf_goldens.py ANCHORS_CURVES_DIR [--three NODE_PROJECT_DIR]

Writes, next to this script:
  samplers2.glb            two animations; morph-target weights (STEP, LINEAR, CUBICSPLINE,
                           2 targets), a LINEAR rotation stored as normalised int16, a STEP
                           rotation stored as normalised int8, a STEP translation
  samplers2.gltf + .bin    the same document with an external buffer file
  samplers2_embedded.gltf  the same document with a base64 data: URI buffer
  samplers2.out.json       {"times": [...], "channels": {"<anim>/<node>.<path>": [[t, [v...]], ...]}}
  samplers2.three.json     (with --three) three.js r187's values at the same times, by node

06_gltf_samplers.three.json holds three.js's values for the anchor's 06_gltf_samplers.glb at the
times of 06_gltf_samplers.out.json, from
    node ANCHORS/three_check.mjs 06_gltf_samplers.glb times.json NODE_PROJECT_DIR

Integer outputs are decoded as the spec says (int16: max(c/32767, -1), int8: max(c/127, -1)),
then rounded to float32 like gltf_ref.py does; with --three the GLB is also evaluated by
three.js (GLTFLoader + track interpolants) and the largest differences are printed.
"""

import base64
import json
import os
import struct
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))

TIMES = [round(-0.25 + i * 0.03125, 10) for i in range(89)]  # -0.25 .. 2.5


def quat(axis, angle):
    axis = np.asarray(axis, float)
    axis = axis / np.linalg.norm(axis)
    return list(np.append(axis * np.sin(angle / 2), np.cos(angle / 2)))


def channels_spec():
    """(animation, node, path, interpolation, input, output, storage)."""
    rot_keys = [quat([0, 1, 0], 0.0), quat([0, 1, 0], 1.2), quat([1, 1, 0], 2.0),
                [-c for c in quat([1, 0, 1], 2.9)], quat([0, 0, 1], -0.7)]
    return [
        ("A", "morph_linear", "weights", "LINEAR", [0.0, 0.5, 1.25, 2.0],
         [[0.0, 1.0], [1.0, 0.0], [0.25, 0.75], [0.0, 0.0]], "f32"),
        ("A", "morph_step", "weights", "STEP", [0.1, 0.6, 1.7],
         [[0.5, 0.5], [1.0, 0.2], [0.0, 1.0]], "f32"),
        ("A", "morph_cubic", "weights", "CUBICSPLINE", [0.0, 0.8, 2.2],
         [[9.0, 9.0], [0.0, 1.0], [2.0, -1.0],
          [0.5, 0.5], [1.0, 0.0], [-3.0, 0.25],
          [1.0, 1.0], [0.2, 0.4], [9.0, 9.0]], "f32"),
        ("B", "rot_i16", "rotation", "LINEAR", [0.0, 0.4, 0.9, 1.5, 2.0], rot_keys, "i16"),
        ("B", "rot_i8", "rotation", "STEP", [0.0, 0.7, 1.4], rot_keys[:3], "i8"),
        ("B", "move_step", "translation", "STEP", [0.3, 0.31, 1.9],
         [[1, 2, 3], [-1, 0, 4], [0.5, 0.5, 0.5]], "f32"),
    ]


def encode(values, storage):
    a = np.asarray(values, float)
    if storage == "i16":
        return np.round(a * 32767).astype(np.int16), 5122, True
    if storage == "i8":
        return np.round(a * 127).astype(np.int8), 5120, True
    return a.astype(np.float32), 5126, False


def decode(raw, storage):
    if storage == "i16":
        return np.maximum(raw.astype(float) / 32767.0, -1.0)
    if storage == "i8":
        return np.maximum(raw.astype(float) / 127.0, -1.0)
    return raw.astype(float)


def build():
    blob = bytearray()
    views, accessors, nodes, meshes = [], [], [], []
    anims = {}

    def add(arr, ctype, kind, normalized=False, minmax=False):
        arr = np.ascontiguousarray(arr)
        off = len(blob)
        blob.extend(arr.tobytes())
        while len(blob) % 4:
            blob.append(0)
        views.append({"buffer": 0, "byteOffset": off, "byteLength": arr.nbytes})
        count = arr.shape[0]
        acc = {"bufferView": len(views) - 1, "componentType": ctype, "count": int(count),
               "type": kind}
        if normalized:
            acc["normalized"] = True
        if minmax:
            flat = arr.reshape(count, -1)
            acc["min"] = [float(x) for x in flat.min(axis=0)]
            acc["max"] = [float(x) for x in flat.max(axis=0)]
        accessors.append(acc)
        return len(accessors) - 1

    # One triangle with two morph targets.
    pos = add(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32), 5126, "VEC3", minmax=True)
    t1 = add(np.array([[0, 0, 1], [0, 0, 0], [0, 0, 0]], np.float32), 5126, "VEC3", minmax=True)
    t2 = add(np.array([[0, 0, 0], [0, 0, 1], [0, 0, 0]], np.float32), 5126, "VEC3", minmax=True)
    meshes.append({"primitives": [{"attributes": {"POSITION": pos},
                                   "targets": [{"POSITION": t1}, {"POSITION": t2}]}],
                   "weights": [0.0, 0.0]})
    reference = {}
    for anim, node, path, interp, inp, out, storage in channels_spec():
        n = {"name": node}
        if path == "weights":
            n["mesh"] = 0
        nodes.append(n)
        i_in = add(np.asarray(inp, np.float32), 5126, "SCALAR", minmax=True)
        raw, ctype, normalized = encode(out, storage)
        kind = {"weights": "SCALAR", "rotation": "VEC4", "translation": "VEC3"}[path]
        if path == "weights":
            raw = raw.reshape(-1)  # one scalar per target, targets consecutive
        i_out = add(raw, ctype, kind, normalized)
        a = anims.setdefault(anim, {"name": anim, "samplers": [], "channels": []})
        a["samplers"].append({"input": i_in, "output": i_out, "interpolation": interp})
        a["channels"].append({"sampler": len(a["samplers"]) - 1,
                              "target": {"node": len(nodes) - 1, "path": path}})
        decoded = decode(raw, storage).reshape(len(out), -1)
        reference[(anim, node, path)] = {"name": node, "path": path, "interpolation": interp,
                                         "input": inp, "output": decoded.tolist()}
    doc = {
        "asset": {"version": "2.0", "generator": "make_gltf_goldens.py"},
        "scene": 0, "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes,
        "meshes": meshes, "buffers": [{"byteLength": len(blob)}], "bufferViews": views,
        "accessors": accessors, "animations": list(anims.values()),
    }
    return doc, bytes(blob), reference


def write_glb(doc, blob, path):
    js = json.dumps(doc, separators=(",", ":")).encode()
    while len(js) % 4:
        js += b" "
    total = 12 + 8 + len(js) + 8 + len(blob)
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, total))
        f.write(struct.pack("<II", len(js), 0x4E4F534A) + js)
        f.write(struct.pack("<II", len(blob), 0x004E4942) + blob)


def main(argv):
    anchors = argv[0]
    sys.path.insert(0, anchors)
    import gltf_ref  # noqa: E402

    doc, blob, reference = build()
    write_glb(doc, blob, os.path.join(HERE, "samplers2.glb"))
    ext = json.loads(json.dumps(doc))
    ext["buffers"][0]["uri"] = "samplers2.bin"
    with open(os.path.join(HERE, "samplers2.gltf"), "w") as f:
        json.dump(ext, f, indent=1)
    with open(os.path.join(HERE, "samplers2.bin"), "wb") as f:
        f.write(blob)
    emb = json.loads(json.dumps(doc))
    emb["buffers"][0]["uri"] = ("data:application/octet-stream;base64,"
                                + base64.b64encode(blob).decode())
    with open(os.path.join(HERE, "samplers2_embedded.gltf"), "w") as f:
        json.dump(emb, f, indent=1)

    out = {"times": TIMES, "channels": {}}
    for (anim, node, path), s in reference.items():
        out["channels"][f"{anim}/{node}.{path}"] = [
            [t, [float(x) for x in gltf_ref.evaluate(s, t)]] for t in TIMES]
    text = json.dumps(out, separators=(",", ":")).replace("],[", "],\n[")
    with open(os.path.join(HERE, "samplers2.out.json"), "w") as f:
        f.write(text + "\n")

    if "--three" in argv:
        node_dir = argv[argv.index("--three") + 1]
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(TIMES, f)
            tpath = f.name
        proc = subprocess.run(["node", os.path.join(anchors, "three_check.mjs"),
                               os.path.join(HERE, "samplers2.glb"), tpath,
                               os.path.abspath(node_dir)],
                              capture_output=True, text=True, check=True)
        os.unlink(tpath)
        three = json.loads(proc.stdout)
        with open(os.path.join(HERE, "samplers2.three.json"), "w") as f:
            f.write(proc.stdout)
        print("three.js", three["version"])
        for (anim, node, path), s in reference.items():
            mine = [v for _, v in out["channels"][f"{anim}/{node}.{path}"]]
            # three.js names morph tracks by mesh/node; take the track whose name starts with
            # the node name.
            key = next((k for k in three["samples"] if k == node), None)
            if key is None:
                print(f"{node}: not in three.js output ({sorted(three['samples'])})")
                continue
            worst = 0.0
            for a, b in zip(mine, three["samples"][key]):
                a, b = np.array(a), np.array(b)
                if path == "rotation" and np.dot(a, b) < 0:
                    b = -b
                worst = max(worst, float(np.max(np.abs(a - b))))
            print(f"{anim}/{node}.{path}: max |diff| vs three.js = {worst:.3e}")


if __name__ == "__main__":
    main(sys.argv[1:])
