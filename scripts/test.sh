#!/usr/bin/env bash
# Runs every test of schuler: the Rust core (cargo test) and the Python package (stub check and
# pytest against the installed extension). Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
echo "== cargo test (core) =="
cargo test -p schuler --release
echo "== stubtest (schuler._core stubs match the extension) =="
python -m mypy.stubtest schuler._core --allowlist scripts/stubtest-allowlist.txt
echo "== pytest =="
python -m pytest -q tests
