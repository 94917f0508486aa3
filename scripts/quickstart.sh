#!/usr/bin/env bash
# Fresh machine to a first report: installs the Rust toolchain if it is missing (rustup, user
# install), builds comminute in release mode and runs `comminute run` on the embedded default
# scene. The report lands in out/run/report.html (override: scripts/quickstart.sh OUT_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-out/run}"
if ! command -v cargo >/dev/null 2>&1; then
  if [[ -x "$HOME/.cargo/bin/cargo" ]]; then
    export PATH="$HOME/.cargo/bin:$PATH"
  else
    echo "quickstart: installing the Rust toolchain (rustup) ..." >&2
    curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal
    export PATH="$HOME/.cargo/bin:$PATH"
  fi
fi
start=$(date +%s)
cargo build --release --bin comminute
built=$(date +%s)
"${CARGO_TARGET_DIR:-target}/release/comminute" run --out "$out"
done=$(date +%s)
echo "quickstart: build $((built - start)) s, run $((done - built)) s; open $out/report.html" >&2
