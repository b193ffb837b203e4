#!/usr/bin/env bash
# The README's test command: sets up what the tests need on a fresh machine (only the Rust
# toolchain is assumed), then builds the engine for the browser and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."

# The engine must build for wasm32 on its own (STYLE.md).
if command -v rustup >/dev/null 2>&1 && ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    rustup target add wasm32-unknown-unknown
fi
echo "== engine for wasm32-unknown-unknown"
cargo build --locked --release -p quadflat-engine -p quadflat-web --target wasm32-unknown-unknown

echo "== the engine depends on no graphics, window or browser crate"
if cargo tree --locked -p quadflat-engine -e normal --prefix none | grep -E '^(egui|eframe|wgpu|winit|web-sys|wasm-bindgen) '; then
    echo "quadflat-engine must not depend on the crates above" >&2
    exit 1
fi

echo "== tests (release: the paper reproductions fly thousands of closed loops)"
log=$(mktemp)
set +e
cargo test --locked --release --workspace 2>&1 | tee "$log"
status=${PIPESTATUS[0]}
set -e
# One closing line over every test binary and the doc-tests.
awk '/^test result:/ { p += $4; f += $6 } END { printf "tests: %d passed, %d failed\n", p, f }' "$log"
rm -f "$log"
exit "$status"
