#!/usr/bin/env python3
"""Writes the bad-input corpus (run from this folder; the files are committed).

Each file is hostile or broken in one way; cases.txt says which command reads it and what
the error message must say. Files named fuzz_* are what the fuzz targets found, kept as they
were found (not made here). Generated files (10^6-line scripts, deep nesting) are made by the
test itself so they are not committed.
"""
import json, os, struct, zlib

os.makedirs("files", exist_ok=True)
os.makedirs("good", exist_ok=True)

def w(name, data):
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(os.path.join("files", name), mode) as f:
        f.write(data)

CUBE = """v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1
f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8
"""
with open("good/cube.obj", "w") as f:
    f.write(CUBE)

def png(width, height, rows=None, truncate=None):
    def chunk(t, d):
        c = struct.pack(">I", len(d)) + t + d
        return c + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
    if rows is not None:
        out += chunk(b"IDAT", zlib.compress(rows))
    out += chunk(b"IEND", b"")
    return out[:truncate] if truncate else out

# 4x4 opaque grey image, for commands that need a second, good image.
with open("good/grey4.png", "wb") as f:
    f.write(png(4, 4, b"".join(b"\x00" + b"\x80\x80\x80\xff" * 4 for _ in range(4))))
with open("good/grey8.png", "wb") as f:
    f.write(png(8, 8, b"".join(b"\x00" + b"\x80\x80\x80\xff" * 8 for _ in range(8))))

# --- OBJ
w("obj_garbage.obj", bytes(range(256)) * 4)
w("obj_face_two_corners.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n")
w("obj_nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
w("obj_inf.obj", "v 0 0 0\nv inf 0 0\nv 0 1 0\nf 1 2 3\n")
w("obj_index_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
w("obj_index_zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
w("obj_negative_index_out_of_range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -5 1 2\n")
w("obj_bad_number.obj", "v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n")
w("obj_missing_coordinate.obj", "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n")
w("obj_empty.obj", "")
w("obj_huge_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999999\n")
w("obj_truncated.obj", CUBE[: len(CUBE) // 2] + "f 1 2")
w("obj_huge_exponent.obj", "v 0 0 1e999\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
w("obj_only_comments.obj", "# nothing\n# here\n")
# --- PLY
w("ply_truncated_header.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n")
w("ply_huge_count.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 99999999999\n"
  b"property float x\nproperty float y\nproperty float z\nend_header\n" + b"\0" * 64)
w("ply_binary_truncated.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
  b"property float x\nproperty float y\nproperty float z\nelement face 1\n"
  b"property list uchar int vertex_indices\nend_header\n" + struct.pack("<5f", 0, 0, 0, 1, 0))
w("ply_nan.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
  "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
  "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n")
w("ply_index_out_of_range.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
  "property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
  "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
w("ply_bad_format.ply", "ply\nformat mystery 1.0\nelement vertex 0\nend_header\n")
w("ply_garbage.ply", b"ply\n" + bytes(range(256)))
w("ply_negative_count.ply", "ply\nformat ascii 1.0\nelement vertex -3\nproperty float x\nend_header\n")
w("ply_huge_list.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
  b"property float x\nproperty float y\nproperty float z\nelement face 1\n"
  b"property list uint int vertex_indices\nend_header\n" + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
  + struct.pack("<I", 0xFFFFFFF0))
# --- STL
w("stl_truncated_binary.stl", b"\0" * 80 + struct.pack("<I", 1000) + b"\0" * 100)
w("stl_huge_count.stl", b"\0" * 80 + struct.pack("<I", 0xFFFFFFFF) + b"\0" * 50)
w("stl_ascii_garbage.stl", "solid x\n facet normal a b c\n  outer loop\n")
w("stl_ascii_nan.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex nan 0 0\n"
  "vertex 0 1 0\nendloop\nendfacet\nendsolid x\n")
w("stl_short.stl", b"\0" * 20)
# --- glTF
TRI = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"
def gltf(uri, nodes='[{"mesh": 0}]', count=3, indices=None):
    d = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
         "nodes": json.loads(nodes),
         "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
         "accessors": [{"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3",
                        "min": [0, 0, 0], "max": [1, 1, 0]}],
         "bufferViews": [{"buffer": 0, "byteLength": 36}],
         "buffers": [{"byteLength": 36, "uri": uri}]}
    return json.dumps(d)
DATA = "data:application/octet-stream;base64," + TRI
w("gltf_garbage.glb", b"glTF" + bytes(range(200)))
w("gltf_bad_json.gltf", "{\"asset\": ")
w("gltf_escape.gltf", gltf("../../../../etc/passwd"))
w("gltf_escape_encoded.gltf", gltf("%2e%2e/%2e%2e/etc/passwd"))
w("gltf_absolute.gltf", gltf("/etc/passwd"))
w("gltf_cycle.gltf", gltf(DATA, '[{"mesh": 0, "children": [1]}, {"children": [0]}]'))
w("gltf_accessor_overrun.gltf", gltf(DATA, count=300))
w("gltf_no_meshes.gltf", json.dumps({"asset": {"version": "2.0"}}))
w("glb_truncated.glb", b"glTF" + struct.pack("<II", 2, 1 << 30) + b"\0" * 12)
# --- meshes that parse but are wrong for the command
w("shape_open.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\n")
w("shape_nonmanifold.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\n"
  "f 1 2 3\nf 2 1 4\nf 1 2 5\n")
torus = []
n, m = 8, 6
import math
for i in range(n):
    for j in range(m):
        a, b = 2 * math.pi * i / n, 2 * math.pi * j / m
        torus.append("v %r %r %r" % ((1 + 0.3 * math.cos(b)) * math.cos(a), 0.3 * math.sin(b),
                                      (1 + 0.3 * math.cos(b)) * math.sin(a)))
for i in range(n):
    for j in range(m):
        p = lambda a, b: (a % n) * m + (b % m) + 1
        torus.append("f %d %d %d" % (p(i, j), p(i + 1, j), p(i + 1, j + 1)))
        torus.append("f %d %d %d" % (p(i, j), p(i + 1, j + 1), p(i, j + 1)))
w("shape_torus_genus1.obj", "\n".join(torus) + "\n")
w("blend_target_other_faces.obj", CUBE.replace("f 1 4 3\nf 1 3 2\n", "f 1 4 2\nf 4 3 2\n"))
w("mesh.xyz", "not a mesh format\n")
# --- images
w("png_truncated.png", png(4, 4, b"\0" * 68, truncate=40))
w("png_zero_width.png", png(0, 4, b""))
w("png_garbage.png", b"\x89PNG\r\n\x1a\n" + bytes(range(100)))
w("png_huge.png", png(100000, 100000, b"\0" * 64))
w("jpeg_truncated.jpg", b"\xff\xd8\xff\xe0\x00\x10JFIF\x00\x01")
w("png_text_pretending.png", "this is text, not an image\n")
# --- JSON specs
w("deform_not_json.json", "{stages: [")
w("deform_stages_wrong_type.json", '{"stages": 3}')
w("deform_unknown_type.json", '{"stages": [{"type": "warp"}]}')
w("deform_zero_box.json", '{"stages": [{"type": "lattice", "origin": [0,0,0], "size": [0,1,1], "resolution": [2,2,2]}]}')
w("deform_resolution_zero.json", '{"stages": [{"type": "lattice", "origin": [0,0,0], "size": [1,1,1], "resolution": [0,2,2]}]}')
w("deform_huge_number.json", '{"stages": [{"type": "simple_deform", "mode": "twist", "angle": 1e999}]}')
w("deform_seed_out_of_range.json", '{"stages": [{"type": "pull", "seeds": [99999], "move": [0,1,0], "radius": 1}]}')
w("deform_negative_radius.json", '{"stages": [{"type": "pull", "seeds": [0], "move": [0,1,0], "radius": -1}]}')
w("deform_bad_mode.json", '{"stages": [{"type": "simple_deform", "mode": "melt", "angle": 10}]}')
w("deform_huge_resolution.json", '{"stages": [{"type": "lattice", "origin": [0,0,0], "size": [1,1,1], "resolution": [100000,100000,100000]}]}')
w("curve_not_json.json", "[1, 2")
w("curve_keys_wrong_type.json", '{"keys": "many"}')
w("curve_bad_interpolation.json", '{"keys": [{"t": 1, "v": 0, "interpolation": "WIGGLE"}, {"t": 2, "v": 1}]}')
w("curve_nan_key.json", '{"keys": [{"t": 1, "v": 1e999}, {"t": 2, "v": 1}]}')
w("curve_key_without_value.json", '{"keys": [{"t": 1}, {"t": 2, "v": 1}]}')
w("morph_lines_not_json.json", "lines: none")
w("morph_lines_wrong_type.json", '{"pairs": [[1, 2, 3]]}')
w("morph_lines_one_point.json", '{"pairs": [{"src": [[1, 1]], "dst": [[1, 1], [2, 2]]}]}')
w("blend_weights_not_json.json", "{weights")
w("blend_weights_wrong_type.json", '{"frames": "1-3", "weights": {"smile": "high"}}')
# --- scripts
w("script_syntax.inb", "object a\na.tx = 1 +\n")
w("script_unknown_statement.inb", "object a\nwiggle a\n")
w("script_conflict.inb", "object a\nchange a.tx to 1 from frame 1 to frame 10\nchange a.tx to 5 from frame 5 to frame 20\n")
w("script_cycle.inb", "object a\na.tx = a.ty + 1\na.ty = a.tx * 2\n")
w("script_bad_utf8.inb", b"object a\na.tx = \xff\xfe 1\n")
w("script_unknown_node.inb", "node n = melt(1)\n")
w("script_missing_mesh.inb", "node n = mesh(\"no_such_mesh.obj\")\nobject a { geometry n }\n")
w("script_frames_reversed.inb", "frames 10 to 1\nobject a\n")
w("script_unknown_channel.inb", "object a\na.tx = b.ty\n")
w("script_nul_bytes.inb", b"object a\x00\na.tx = 1\n")
w("script_unterminated_block.inb", "object a\nexpression {\n a.tx = 1\n")
w("script_escape_path.inb", "node n = mesh(\"../../../../etc/passwd\")\nobject a { geometry n }\n")
# --- good companions
with open("good/lines.json", "w") as f:
    f.write(json.dumps({"pairs": [{"src": [[0, 0], [3, 3]], "dst": [[0, 1], [3, 2]]}]}))
with open("good/w.json", "w") as f:
    f.write('{"frames": "1-2", "weights": {"t": [[1, 0], [2, 1]]}}')
with open("good/scene.inb", "w") as f:
    f.write("frames 1 to 4\nimage 32 24\nnode c = cube()\nobject box { geometry c }\n"
            "key box.ry 0 at 1, 90 at 4\n")
with open("good/twist.json", "w") as f:
    f.write('{"stages": [{"type": "simple_deform", "mode": "twist", "angle": 45, "axis": "Z"}]}')
