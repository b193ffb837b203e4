#!/usr/bin/env bash
# Builds the browser version of the playground into dist/: index.html, the wasm-bindgen JS
# glue, the optimised .wasm, and the book (docs/, mdBook) in dist/docs/, whose live demos
# embed the page. Installs what it needs on a fresh machine (the wasm32 target,
# wasm-bindgen-cli at the version Cargo.lock names, mdBook). Serve it with
#   cargo run --release -p quadflat -- serve
set -euo pipefail
cd "$(dirname "$0")/.."

if command -v rustup >/dev/null 2>&1 && ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    rustup target add wasm32-unknown-unknown
fi

# The CLI must match the wasm-bindgen crate in Cargo.lock exactly.
want=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
if [ -z "$want" ]; then
    echo "web/build.sh: Cargo.lock names no wasm-bindgen version" >&2
    exit 1
fi
have=$(wasm-bindgen --version 2>/dev/null | awk '{ print $2 }' || true)
if [ "$have" != "$want" ]; then
    echo "== installing wasm-bindgen-cli $want (found: ${have:-none})"
    # Not --locked: the CLI's own lockfile names a crate version the registry lacks.
    cargo install wasm-bindgen-cli --version "$want"
fi

# The book's tool, at a fixed version (its HTML is what the browser tests read).
mdbook_want=0.5.4
mdbook_have=$(mdbook --version 2>/dev/null | awk '{ print $2 }' | tr -d v || true)
if [ "$mdbook_have" != "$mdbook_want" ]; then
    echo "== installing mdbook $mdbook_want (found: ${mdbook_have:-none})"
    cargo install mdbook --locked --version "$mdbook_want" --no-default-features --features search
fi

echo "== building quadflat-web for wasm32 (profile web: fat LTO, one codegen unit)"
cargo build --locked --profile web -p quadflat-web --target wasm32-unknown-unknown
target_dir=$(cargo metadata --format-version 1 --no-deps | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
wasm="$target_dir/wasm32-unknown-unknown/web/quadflat_web.wasm"

# Build into a fresh directory and swap it in, so dist/ is never half-written.
tmp=$(mktemp -d dist.tmp.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
wasm-bindgen --target web --no-typescript --out-dir "$tmp" "$wasm"
cp index.html "$tmp/index.html"
echo "== the book (mdbook build docs) into dist/docs/"
mdbook build docs --dest-dir "$PWD/$tmp/docs"
rm -rf dist
mv "$tmp" dist
trap - EXIT

# Every .wasm the page ships, raw and with gzip -9 (the test command holds the sum to
# 3,000,000 bytes).
raw=$(cat dist/*.wasm | wc -c)
gz=$(for f in dist/*.wasm; do gzip -9 -c "$f"; done | wc -c)
echo "== dist/ ready: the shipped .wasm is $raw bytes raw, $gz bytes gzip -9"
echo "   serve: cargo run --release -p quadflat -- serve (or python3 -m http.server 8080 --bind 127.0.0.1 --directory dist)"
