#!/usr/bin/env bash
# Runs every test of rprkin: formatting, lints, docs, Rust tests (unit,
# integration, property, doctests including the README's examples) and, once
# the Python package exists, the Python tests in a local virtual environment.
# It sets up what it needs itself; CI (.ci/run) calls exactly this script.
set -euo pipefail
cd "$(dirname "$0")"

step() { printf '\n== %s\n' "$*"; }

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (all targets, -D warnings)"
cargo clippy --workspace --all-targets --locked -- -D warnings

step "cargo doc (warnings are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked

step "cargo test (workspace: unit, integration, property and doc tests)"
cargo test --workspace --locked

if [ -f crates/py/pyproject.toml ]; then
  step "Python: build the extension into .venv and run pytest"
  python3 -m venv .venv
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet -r crates/py/requirements-test.txt
  .venv/bin/python -m pip install --quiet ./crates/py
  .venv/bin/python -m pytest -q crates/py/tests
fi

step "all tests passed"
