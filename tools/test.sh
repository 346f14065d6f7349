#!/usr/bin/env bash
# Runs every test of the project on a fresh machine: sets up the Python virtual
# environment with the test-only references (Pinocchio, example-robot-data), checks that
# the committed Pinocchio fixtures are reproduced by the installed Pinocchio, checks
# formatting and lints, and runs the whole Cargo workspace's tests.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ ! -x .venv/bin/python ]; then
    python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r tools/requirements-test.txt

echo "== Pinocchio reference fixtures"
.venv/bin/python tools/pinocchio_reference.py --check

echo "== cargo fmt / clippy"
cargo fmt --all --check
cargo clippy --workspace --all-targets --quiet -- -D warnings

echo "== cargo test"
cargo test --workspace --all-targets
cargo test --workspace --doc
