"""Tree evaluation rate: evojit's tree interpreter and tree JIT against Operon's EvaluateTrees,
one thread each, on the very same trees and rows, measured one after the other in one run.

evojit's side is `target/release/examples/tree_rate` (the `tree` bench's workload); it also
exports the trees (prefix tokens), the rows and its interpreter's predictions. Here the trees
become Operon trees node by node (Operon stores a tree as the reverse of our prefix order:
children right to left, then the parent), and Operon's predictions are checked against ours
before any timing, so that both tools evaluate the same functions.

Operation map (Operon's closest equivalents of the f32 machine's protected operations):
add sub mul div sin cos exp abs aq -> Add Sub Mul Div Sin Cos Exp Abs Aq; log -> Logabs
(ours: log|x|, 0 at 0); sqrt -> Sqrtabs (ours: sqrt|x|). Division differs only where a divisor
is exactly 0 (ours gives 1), log only at exactly 0.

Rate = tree nodes x rows / median seconds of a pass over all trees, for every tool the same count.
evojit's passes also reduce each tree's predictions to the scaled-MSE fitness (fused), which
Operon's EvaluateTrees does not do, so evojit does a little more work per pass.

Usage: python eval_rate.py [--seconds 2] [--trees 32] [--cases 10000] [--seed 11]
"""
import argparse
import json
import platform
import subprocess
import time
from pathlib import Path

import numpy as np
import pyoperon as op

ROOT = Path(__file__).resolve().parents[2]
OPS = {"add": "Add", "sub": "Sub", "mul": "Mul", "div": "Div", "sin": "Sin", "cos": "Cos",
       "exp": "Exp", "log": "Logabs", "sqrt": "Sqrtabs", "abs": "Abs", "aq": "Aq"}


def operon_tree(tokens, pset, hashes):
    variables = pset["terminals"]
    constants = pset["constants"]
    nodes = []
    for tok in reversed(tokens):
        if tok.startswith("#"):
            n = op.Node(op.NodeType.Constant)
            n.Value = float(constants[int(tok[1:])])
        elif tok in variables:
            n = op.Node(op.NodeType.Variable)
            n.HashValue = hashes[variables.index(tok)]
            n.Value = 1.0
        else:
            n = op.Node(getattr(op.NodeType, OPS[tok]))
        nodes.append(n)
    return op.Tree(nodes).UpdateNodes()


def per_pass(budget, f):
    """The median seconds of one call of f over calls for about budget (at least five), as
    tree_rate measures evojit: robust to the preemptions of a shared machine."""
    f()
    times, start = [], time.perf_counter()
    while len(times) < 5 or time.perf_counter() - start < budget:
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--trees", type=int, default=32)
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--work", default=str(ROOT / "target" / "operon-rate"))
    args = ap.parse_args()
    work = Path(args.work)
    exe = ROOT / "target" / "release" / "examples" / "tree_rate"
    ours = json.loads(subprocess.run(
        [str(exe), "--trees", str(args.trees), "--cases", str(args.cases), "--seed", str(args.seed),
         "--seconds", str(args.seconds), "--export", str(work)],
        check=True, capture_output=True, text=True).stdout)

    doc = json.loads((work / "trees.json").read_text())
    pset, tokens = doc["primitive_set"], doc["trees"]
    data = np.loadtxt(work / "data.csv", delimiter=",", skiprows=1, dtype=np.float32)
    ds = op.Dataset(np.asfortranarray(data))
    hashes = [v.Hash for v in ds.Variables]
    trees = [operon_tree(t, pset, hashes) for t in tokens]
    nodes = sum(t.Length for t in trees)
    assert nodes == ours["nodes"], (nodes, ours["nodes"])
    rows = ds.Rows
    rng = op.Range(0, rows)
    result = np.zeros((len(trees), rows), dtype=np.float32)
    op.EvaluateTrees(trees, ds, rng, result, 1)

    # The same functions? Compare with evojit's interpreter where both are finite.
    mine = np.fromfile(work / "predictions.f32", dtype="<f4").reshape(len(trees), rows)
    both = np.isfinite(mine) & np.isfinite(result)
    close = np.isclose(mine, result, rtol=1e-3, atol=1e-5) & both
    agree = close.sum() / max(both.sum(), 1)
    same_nonfinite = (~np.isfinite(mine) == ~np.isfinite(result)).mean()
    trees_agree = int(((close | ~both).mean(axis=1) >= 0.999).sum())

    secs = per_pass(args.seconds, lambda: op.EvaluateTrees(trees, ds, rng, result, 1))
    operon_rate = nodes * rows / secs

    print(f"python {platform.python_version()}, pyoperon {op.__version__ if hasattr(op, '__version__') else '0.6.2'}, "
          f"numpy {np.__version__}; {len(trees)} trees, {nodes} nodes, {rows} rows, one thread")
    print(f"check: Operon's predictions match evojit's interpreter on {100 * agree:.2f} % of the "
          f"{both.sum()} finite entries (rtol 1e-3); finiteness agrees on {100 * same_nonfinite:.2f} %; "
          f"{trees_agree} of {len(trees)} trees agree on at least 99.9 % of the rows")
    print()
    print("| evaluator | median seconds per pass | node evaluations / s | vs Operon |")
    print("| --- | ---: | ---: | ---: |")
    table = [("Operon EvaluateTrees", secs, operon_rate),
             ("evojit tree interpreter (batched)", ours["interp"]["median_seconds_per_pass"],
              ours["interp"]["node_evals_per_second"]),
             ("evojit tree JIT incl. translation + compile", ours["jit_with_compile"]["median_seconds_per_pass"],
              ours["jit_with_compile"]["node_evals_per_second"]),
             ("evojit tree JIT, compiled code only", ours["jit_run"]["median_seconds_per_pass"],
              ours["jit_run"]["node_evals_per_second"])]
    for name, s, r in table:
        print(f"| {name} | {s * 1e3:.3f} ms | {r / 1e9:.3f} G | {r / operon_rate:.2f}x |")
    print()
    print(f"tree JIT (incl. compile) / tree interpreter: "
          f"{ours['jit_with_compile']['node_evals_per_second'] / ours['interp']['node_evals_per_second']:.2f}x")


if __name__ == "__main__":
    main()
