#!/usr/bin/env bash
# Renders SCENE.inb to a GLB, evaluates it at every frame, and checks the GLB in three.js
# (headless Chromium) against `inbetween eval` (see threejs_check.mjs). Optional; not in CI.
#   bash benches/peers/threejs_check.sh [SCENE.inb] [--order xyz]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
scene="${1:-$root/crates/script/tests/scenes/chapter_anima.inb}"; shift || true
bin="${INBETWEEN_BIN:-$root/target/release/inbetween}"
[ -x "$bin" ] || (cd "$root" && cargo build --release -q -p inbetween-cli)
out="$(mktemp -d)"
"$bin" -q render "$scene" -o "$out" --format gltf
"$bin" eval "$scene" > "$out/eval.json"
glb="$(ls "$out"/*.glb | head -1)"
# `check` says "frames A..B at N fps"; the glTF's time 0 is frame A.
info="$("$bin" check "$scene" 2>&1)"
start="$(sed -nE 's/.*frames (-?[0-9.]+)\.\..*/\1/p' <<<"$info")"
fps="$(sed -nE 's/.* at ([0-9.]+) fps.*/\1/p' <<<"$info")"
node "$root/benches/peers/threejs_check.mjs" --glb "$glb" --eval "$out/eval.json" --fps "$fps" --start "$start" "$@"
