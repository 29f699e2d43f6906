#!/usr/bin/env bash
# Linear GP vs tree GP vs Operon on the built-in problems, one budget (docs/trees.md).
#   bash scripts/operon/sr_compare.sh [--seeds 1] [--problems koza-1,nguyen-7]
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
bash scripts/operon/setup.sh >/dev/null
exec target/operon-venv/bin/python scripts/operon/sr_compare.py "$@"
