#!/usr/bin/env bash
# Browser tests of `inbetween serve`: installs Debian's chromium and playwright-core when
# missing, builds the binary (or uses $INBETWEEN_BIN), runs the tests. Exit 0 = all pass.
#
#   crates/web/e2e/run.sh                     build with cargo, then test
#   INBETWEEN_BIN=target/release/inbetween crates/web/e2e/run.sh
#   UPDATE_REFERENCE=1 crates/web/e2e/run.sh  rewrite the reference screenshot
#   INBETWEEN_E2E_PERF=warn ...               report (not fail on) the performance targets
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../../.." && pwd)"

if [ ! -x "${CHROMIUM_PATH:-/usr/bin/chromium}" ]; then
  echo "e2e: installing Debian's chromium"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends chromium >/dev/null
fi
if [ ! -d "$here/node_modules/playwright-core" ]; then
  echo "e2e: npm ci (playwright-core; no browser download)"
  (cd "$here" && npm ci --no-audit --no-fund --silent)
fi
if [ -z "${INBETWEEN_BIN:-}" ]; then
  echo "e2e: cargo build --release -p inbetween-cli --locked"
  (cd "$repo" && cargo build --release -p inbetween-cli --locked)
  INBETWEEN_BIN="${CARGO_TARGET_DIR:-$repo/target}/release/inbetween"
fi
export INBETWEEN_BIN
echo "e2e: binary $INBETWEEN_BIN; load: $(uptime | sed 's/.*load average: //')"
node "$here/editor.test.mjs"
