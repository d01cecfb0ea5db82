"""Regenerates the Blender goldens in this folder (needs bpy 4.2, e.g. `pip install bpy==4.2.0`).

    python make_goldens.py ANCHORS_DIR SEED [SEED ...]

ANCHORS_DIR is shared/anchors/curves (fuzz_blender.py, blender_eval.py). For each seed this
runs `fuzz_blender.py --seed SEED --per-focus 25 --goldens ...` and writes
blender/seedSEED.jsonl: one curve per line, {"spec": <curve JSON without "times">,
"keys": [[co, handle_left, handle_right], ...], "samples": [[t, v], ...]} with Blender's
output copied verbatim (float32 values printed as doubles).
"""

import json
import os
import subprocess
import sys
import tempfile


def main(argv):
    anchors, seeds = argv[0], argv[1:]
    here = os.path.dirname(os.path.abspath(__file__))
    for seed in seeds:
        with tempfile.TemporaryDirectory() as tmp:
            raw = os.path.join(tmp, "raw.jsonl")
            subprocess.run([sys.executable, "fuzz_blender.py", "--seed", seed, "--per-focus", "25",
                            "--goldens", raw], cwd=anchors, check=True)
            out = os.path.join(here, "blender", f"seed{seed}.jsonl")
            with open(raw) as f, open(out, "w") as g:
                for line in f:
                    d = json.loads(line)
                    spec = dict(d["spec"])
                    spec.pop("times", None)
                    keys = [[k["co"], k["handle_left"], k["handle_right"]] for k in d["blender"]["keys"]]
                    g.write(json.dumps({"spec": spec, "keys": keys,
                                        "samples": d["blender"]["samples"]},
                                       separators=(",", ":")) + "\n")


if __name__ == "__main__":
    main(sys.argv[1:])
