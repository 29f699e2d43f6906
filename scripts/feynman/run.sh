#!/usr/bin/env bash
# evojit vs Operon on the 16 Feynman problems (docs/feynman.md): builds evojit, installs
# pyoperon and sympy in target/operon-venv (scripts/operon/setup.sh), then runs run.py.
#   bash scripts/feynman/run.sh [--problems feynman-I.6.2,...] [--seeds 1,2,3] [--budget 30]
#                               [--evojit-args "--representation tree"] [--sequential]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
bash scripts/operon/setup.sh --evojit-only >/dev/null
exec target/operon-venv/bin/python scripts/feynman/run.py "$@"
