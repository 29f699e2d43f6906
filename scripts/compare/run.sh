#!/usr/bin/env bash
# Reproduce docs/comparison.md: evojit vs Operon (pyoperon) vs gplearn.
#   bash scripts/compare/run.sh            # all problems, seeds 1..5 (~15-20 min on 2 cores)
#   SEEDS=1 PROBLEMS=koza-1 bash scripts/compare/run.sh   # quick smoke run
# Env: EVOJIT (binary, default target/release/evojit, built if missing),
#      WORK (output folder, default target/compare), PYTHON (default python3).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$ROOT"
HERE=scripts/compare
VENV=target/compare-venv
EVOJIT="${EVOJIT:-target/release/evojit}"
WORK="${WORK:-target/compare}"
SEEDS="${SEEDS:-1,2,3,4,5}"
PROBLEMS="${PROBLEMS:-koza-1,nguyen-5,nguyen-7,keijzer-6,keijzer-14,pagie-1,friedman1-10k}"

if [ ! -x "$EVOJIT" ]; then
  cargo build --release -p evojit-robots
fi
if [ ! -x "$VENV/bin/python" ]; then
  "${PYTHON:-python3}" -m venv "$VENV"
fi
"$VENV/bin/pip" install -q -r "$HERE/requirements.txt"

echo "evojit: $("$EVOJIT" --version), sha256 $(sha256sum "$EVOJIT" | cut -c1-16), git $(git rev-parse --short HEAD)$(git diff --quiet HEAD -- engine jit robots || echo ' (work tree has uncommitted changes)')"
"$VENV/bin/python" -c 'import platform, pyoperon, gplearn, sklearn, numpy; print("python", platform.python_version(), "| gplearn", gplearn.__version__, "| scikit-learn", sklearn.__version__, "| numpy", numpy.__version__)'
"$VENV/bin/pip" show pyoperon | grep -i '^version' | sed 's/^/pyoperon /'
nproc | sed 's/^/cores: /'

start=$(date +%s)
"$VENV/bin/python" "$HERE/compare.py" --evojit "$EVOJIT" --work "$WORK" --seeds "$SEEDS" --problems "$PROBLEMS"
"$VENV/bin/python" "$HERE/report.py" "$WORK/runs.csv" > "$WORK/tables.md"
echo "total: $(( $(date +%s) - start )) s; tables in $WORK/tables.md, per-run rows in $WORK/runs.csv"
