#!/usr/bin/env bash
# Tree evaluation rate, side by side in one run, one thread: evojit's tree interpreter and
# tree JIT (the `tree` bench's 32 trees over 10 000 rows) against Operon's EvaluateTrees on
# the very same trees and rows. See docs/trees.md.
#   bash scripts/operon/eval_rate.sh [--seconds 2] [--trees 32] [--cases 10000]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
bash scripts/operon/setup.sh >/dev/null
exec target/operon-venv/bin/python scripts/operon/eval_rate.py "$@"
