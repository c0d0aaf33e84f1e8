#!/usr/bin/env bash
# Runs every test of rprkin: formatting, lints, docs, Rust tests (unit,
# integration, property, golden-image, end-to-end and doctests, the README's
# examples included) and the Python tests in a local virtual environment
# (.venv). It sets up what it needs itself; CI (.ci/run) calls exactly this.
set -euo pipefail
cd "$(dirname "$0")"

step() { printf '\n== %s\n' "$*"; }

# need WHAT WARNING PACKAGE...: install the Debian packages with apt-get when
# running as root (the package lists updated once a run), else print WARNING.
updated=
need() {
  local what="$1" warning="$2"
  shift 2
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    step "installing $what (apt-get)"
    if [ -z "$updated" ]; then
      apt-get update -qq || return 0 # no lists, no install: the tests say what is missing
      updated=1
    fi
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null
  else
    echo "warning: $warning" >&2
  fi
}

# Rendering tests run on Mesa's CPU drivers: wgpu's GL backend through EGL
# needs libEGL_mesa and the DRI drivers. Install them when missing (as root).
if ! ldconfig -p 2>/dev/null | grep -q 'libEGL_mesa\.so'; then
  need "Mesa's EGL/GL drivers" "Mesa's EGL driver (libegl-mesa0) is missing; rendering tests will fail without a GPU" \
    libegl-mesa0 libgl1-mesa-dri
fi

# wgpu prefers Vulkan where it has a driver: Mesa's software one (lavapipe)
# made the golden references. Install it when missing (as root); the
# renderer's tests also run on GL below.
if ! ls /usr/share/vulkan/icd.d/lvp_icd*.json >/dev/null 2>&1; then
  need "Mesa's Vulkan driver, lavapipe" "Mesa's Vulkan driver (mesa-vulkan-drivers) is missing; rendering tests run on GL only" \
    mesa-vulkan-drivers
fi

# Videos (`--video`) are made by ffmpeg: install it when missing (as root), and
# then require it in the tests (RPRKIN_REQUIRE_FFMPEG) rather than skip them.
if ! command -v ffmpeg >/dev/null || ! command -v ffprobe >/dev/null; then
  need ffmpeg "ffmpeg is missing; the video test checks only the error without it" ffmpeg
fi
if command -v ffmpeg >/dev/null && command -v ffprobe >/dev/null; then
  export RPRKIN_REQUIRE_FFMPEG=1
fi

# The window's tests open a real window on a virtual X display: install
# Xvfb and what winit needs when missing (as root), then require them
# (RPRKIN_REQUIRE_XVFB) rather than skip that test.
if ! command -v xvfb-run >/dev/null || ! ldconfig -p 2>/dev/null | grep -q 'libxkbcommon-x11\.so'; then
  need "Xvfb and the X11 libraries winit loads" "xvfb-run or libxkbcommon-x11 is missing; the real-window test is skipped" \
    xvfb xauth libxkbcommon-x11-0 libx11-xcb1 libxcursor1 libxrandr2 libxi6
fi
if command -v xvfb-run >/dev/null; then
  export RPRKIN_REQUIRE_XVFB=1
fi

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (all targets, -D warnings)"
cargo clippy --workspace --all-targets --locked -- -D warnings

step "cargo doc (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked

step "the Python bindings depend on the libraries, not on the program"
if cargo tree -p rprkin-py -e normal --prefix none --locked | grep -E '^(clap|indicatif|rprkin) v'; then
  echo "rprkin-py must not depend on the program or its command-line crates" >&2
  exit 1
fi

step "crates built without a unit-test harness (test = false) have no unit tests"
if grep -rlE '#\[(test|cfg\(test\))\]' src crates/gui/src crates/py/src; then
  echo "these files hold unit tests, which cargo test would not run: move them to tests/ or set test = true" >&2
  exit 1
fi

step "cargo test (workspace: unit, integration, property and doc tests)"
cargo test --workspace --locked

step "the renderer and the window's view on wgpu's GL backend too (Vulkan is preferred when both exist)"
WGPU_BACKEND=gl cargo test --workspace --locked --test render_golden --test snapshots --test real_window

step "Python: tests in .venv (MCAP recordings and the live server read back with Foxglove's schemas)"
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
python_tests=(tests/python)
if [ -f crates/py/pyproject.toml ]; then
  # The extension is built in the debug profile with rprkin-py's feature
  # `workspace-features`, which gives the dependencies the features that
  # `cargo test --workspace` unified (the window's toolkit adds some): maturin
  # then reuses that build and compiles only pyo3 (for its own settings),
  # numpy and rprkin-py, instead of a release build of every dependency (8-9
  # minutes on 2 cores). Check first
  # that every dependency it needs is one cargo test built, and say which not.
  step "Python: the extension's dependencies are those cargo test built"
  artifacts() {
    python3 -c '
import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] != "_rprkin":
        for f in m["filenames"]:
            print(m["package_id"], f)
' | LC_ALL=C sort -u
  }
  tested="$(cargo test --workspace --no-run --locked --message-format=json | artifacts)"
  needed="$(cargo build -p rprkin-py --lib --features workspace-features --locked --message-format=json | artifacts)"
  stale="$(LC_ALL=C comm -23 <(echo "$needed") <(echo "$tested") | cut -d' ' -f1 | LC_ALL=C sort -u)"
  if [ -n "$stale" ]; then
    echo "the extension's build needs these built again, their features differing from cargo test's:" >&2
    echo "$stale" >&2
    echo "give them the workspace's features under rprkin-py's feature workspace-features (crates/py/Cargo.toml)" >&2
    exit 1
  fi
  step "Python: building the rprkin extension (maturin, debug profile) into .venv"
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -r crates/py/requirements-test.txt
  MATURIN_PEP517_ARGS="--profile dev --features workspace-features" \
    .venv/bin/python -m pip install --quiet --disable-pip-version-check ./crates/py
  python_tests+=(crates/py/tests)
fi
RPRKIN_BIN="$PWD/target/debug/rprkin" .venv/bin/python -m pytest -q "${python_tests[@]}"

step "all tests passed"
