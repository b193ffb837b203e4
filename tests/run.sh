#!/usr/bin/env bash
# The README's test command: sets up what the tests need on a fresh machine (the Rust
# toolchain, Python 3 and Node are assumed), then builds the engine for the browser, the
# Python package, and runs every test.
set -euo pipefail
cd "$(dirname "$0")/.."

# The engine must build for wasm32 on its own: the browser build depends on it.
if command -v rustup >/dev/null 2>&1 && ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
    rustup target add wasm32-unknown-unknown
fi
echo "== engine for wasm32-unknown-unknown, on its own"
cargo build --locked --release -p quadflat-engine --target wasm32-unknown-unknown

echo "== the engine depends on no graphics, window or browser crate"
if cargo tree --locked -p quadflat-engine -e normal --prefix none | grep -E '^(egui|eframe|wgpu|winit|web-sys|wasm-bindgen) '; then
    echo "quadflat-engine must not depend on the crates above" >&2
    exit 1
fi

echo "== packages: Xvfb and Mesa's software Vulkan (lavapipe) for the window, Chromium for the browser"
# winit loads the X11 and xkbcommon libraries at run time; wgpu loads the Vulkan loader.
need=()
for pkg in xvfb xauth mesa-vulkan-drivers libvulkan1 libegl1 libxkbcommon-x11-0 libx11-xcb1 libxcursor1 libxi6 libxrandr2 chromium; do
    dpkg -s "$pkg" >/dev/null 2>&1 || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
    sudo=""
    [ "$(id -u)" = 0 ] || sudo=sudo
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

echo "== tests (release: the paper reproductions fly thousands of closed loops)"
log=$(mktemp)
set +e
cargo test --locked --release --workspace 2>&1 | tee "$log"
status=${PIPESTATUS[0]}
echo "== window smoke test under Xvfb"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
cargo test --locked --release -p quadflat --test process -- --ignored window 2>&1 | tee -a "$log"
[ "${PIPESTATUS[0]}" = 0 ] || status=1
echo "== Python package: pip install ./python in a virtual environment, then pytest"
# The environment lives outside the clone and is reused; the extension builds into the
# same target directory as the workspace (its own workspace: safe to share).
target_dir=$(cargo metadata --locked --format-version 1 --no-deps | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
venv="${QUADFLAT_VENV:-$HOME/.cache/quadflat/venv}"
if { [ -x "$venv/bin/python" ] || python3 -m venv "$venv"; } \
    && "$venv/bin/pip" install -q --disable-pip-version-check maturin numpy pytest pandas pyulog "dask[distributed]" nbclient nbformat ipykernel matplotlib jsonschema \
    && PATH="$venv/bin:$PATH" CARGO_TARGET_DIR="$target_dir" "$venv/bin/pip" install -q --disable-pip-version-check --no-build-isolation --force-reinstall --no-deps ./python; then
    QUADFLAT_BIN="$target_dir/release/quadflat" "$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests 2>&1 | tee -a "$log"
    [ "${PIPESTATUS[0]}" = 0 ] || status=1
else
    echo "test result: FAILED. 0 passed; 1 failed; (the Python package did not install)" | tee -a "$log"
    status=1
fi
echo "== browser version (web/build.sh) and the browser tests in headless Chromium"
if bash web/build.sh 2>&1 | tee -a "$log" && (cd tests/browser && npm ci --no-audit --no-fund --loglevel=error); then
    # The module's size: every shipped .wasm, gzip -9, at most 3,000,000 bytes.
    wasm_gz=$(for f in dist/*.wasm; do gzip -9 -c "$f"; done | wc -c)
    if [ "$wasm_gz" -le 3000000 ]; then
        echo "test result: ok. 1 passed; 0 failed; (the shipped .wasm: $wasm_gz bytes gzip -9, at most 3,000,000)" | tee -a "$log"
    else
        echo "test result: FAILED. 0 passed; 1 failed; (the shipped .wasm: $wasm_gz bytes gzip -9, over 3,000,000)" | tee -a "$log"
        status=1
    fi
    QUADFLAT_BIN="$target_dir/release/quadflat" node tests/browser/run.mjs dist target/browser 2>&1 | tee -a "$log"
    [ "${PIPESTATUS[0]}" = 0 ] || status=1
else
    echo "test result: FAILED. 0 passed; 1 failed; (the browser build or its npm install failed)" | tee -a "$log"
    status=1
fi
set -e
# One closing line over every test binary and the doc-tests.
awk '/^test result:/ { p += $4; f += $6 } END { printf "tests: %d passed, %d failed\n", p, f }' "$log"
rm -f "$log"
exit "$status"
