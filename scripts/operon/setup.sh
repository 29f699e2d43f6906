#!/usr/bin/env bash
# Creates target/operon-venv with pyoperon (scripts/operon/requirements.txt) and builds what
# the Operon comparisons run: target/release/evojit and the tree_rate example.
#   bash scripts/operon/setup.sh          (idempotent; PYTHON=python3.11 to choose the interpreter)
#   bash scripts/operon/setup.sh --evojit-only   (skips the tree_rate example: the Feynman runner)
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
VENV=target/operon-venv
if [ ! -x "$VENV/bin/python" ]; then
  "${PYTHON:-python3}" -m venv "$VENV"
fi
"$VENV/bin/pip" install -q -r scripts/operon/requirements.txt
cargo build --release -p evojit-robots --bin evojit
if [ "${1:-}" != "--evojit-only" ]; then
  cargo build --release -p evojit-jit --example tree_rate
fi
"$VENV/bin/python" -c 'import pyoperon, numpy; print("pyoperon ready, numpy", numpy.__version__)'
