#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 60), seeded from corpus/ (made from the
# test data; see README.md), and prints executions and findings per target.
#   bash fuzz/run.sh 300            # five minutes each
#   bash fuzz/run.sh 60 script obj  # only these targets
# Needs cargo-fuzz (`cargo install cargo-fuzz`). The toolchain is stable: RUSTC_BOOTSTRAP lets
# cargo-fuzz pass its flags; no sanitizer (the code is safe Rust), debug assertions on, so
# overflows count as crashes. Crashes land in fuzz/artifacts/<target>/.
set -uo pipefail
cd "$(dirname "$0")"
secs="${1:-60}"; shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(script obj ply stl gltf image curve_json deform_spec morph_project morph_import shape_input tween2d_keys svg_keys)
export RUSTC_BOOTSTRAP=1
cargo fuzz build -s none -a >/dev/null 2>&1 || { echo "build failed: run 'cargo fuzz build -s none -a'"; exit 1; }
for t in "${targets[@]}"; do
  mkdir -p "corpus/$t" "artifacts/$t"
  log="artifacts/$t/last-run.log"
  cargo fuzz run -s none -a "$t" "corpus/$t" -- -max_total_time="$secs" -rss_limit_mb=2048 \
    -timeout=10 -max_len=65536 >"$log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  [ -z "$execs" ] && execs=$(grep -oE '^#[0-9]+' "$log" | tail -1 | tr -d '#')
  found=$(ls "artifacts/$t" | grep -cE '^(crash|timeout|oom|leak|slow-unit)-')
  echo "$t: ${execs:-?} executions in ${secs}s, exit $rc, $found finding(s)"
done
