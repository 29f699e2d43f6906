"""Side-by-side comparison of evojit, Operon (pyoperon) and gplearn.

Every tool is trained and tested on the very CSV files that `evojit regress` writes
(DIR/train.csv, DIR/test.csv).  Train and test R^2 are computed here, in float64, with
the same function for all tools, from each tool's predictions (evojit's via
`evojit eval`).  Runs are strictly sequential.

Usage: python compare.py --evojit PATH --work DIR [--seeds 1,2,3,4,5] [--problems a,b]
Writes DIR/runs.csv (one row per tool x problem x seed).
"""
import argparse
import csv
import json
import os
import re
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import make_data  # noqa: E402

PROBLEMS = ["koza-1", "nguyen-5", "nguyen-7", "keijzer-6", "keijzer-14", "pagie-1", "friedman1-10k"]

# The common budget of the "matched" configurations.
POPULATION = 1000
GENERATIONS = 50           # evojit-matched and Operon: 50 x 1000 = 50k evaluations
GPLEARN_GENERATIONS = 20   # gplearn: 20 x 1000 = 20k evaluations (pure Python: slow)
OPS = ["add", "sub", "mul", "div", "sin", "cos", "log"]  # the common function set

FIELDS = ["problem", "seed", "tool", "r2_train", "r2_test", "seconds", "wall_seconds",
          "evaluations", "size", "size_kind", "tree_nodes", "threads", "expression"]


def r2(y, p):
    y = np.asarray(y, dtype=np.float64)
    p = np.asarray(p, dtype=np.float64)
    if p.shape != y.shape or not np.all(np.isfinite(p)):
        return float("-inf")
    ss_res = float(np.sum((y - p) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")


def load(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    assert header[-1] == "target", header
    return header[:-1], data[:, :-1], data[:, -1]


_BINOP = re.compile(r" [-+*/] ")
_LEAF = re.compile(r"(?<![A-Za-z_0-9.])(?:[A-Za-z_][A-Za-z_0-9]*(?!\s*\()|\d+\.?\d*(?:[eE][-+]?\d+)?)")
_FUNC = re.compile(r"[A-Za-z_][A-Za-z_0-9]*\s*\(")


def tree_nodes(expr):
    """Node count of an infix expression printed as a tree (binary operators spaced,
    unary minus glued to its number): leaves + function calls + binary operators.
    Used for evojit's printed expression (which expands shared sub-results)."""
    return len(_LEAF.findall(expr)) + len(_FUNC.findall(expr)) + len(_BINOP.findall(expr))


def evojit_predict(evojit, model, csv_path):
    out = subprocess.run([evojit, "eval", str(model), str(csv_path)], check=True,
                         capture_output=True, text=True).stdout.split("\n")
    return np.array([float(v) for v in out[1:] if v.strip()])


def evojit_r2(evojit, model, out):
    """Train and test R^2 of an evojit model on the train.csv and test.csv in `out`."""
    _, _, ytr = load(out / "train.csv")
    _, _, yte = load(out / "test.csv")
    return dict(r2_train=r2(ytr, evojit_predict(evojit, model, out / "train.csv")),
                r2_test=r2(yte, evojit_predict(evojit, model, out / "test.csv")))


def run_operon(xtr, ytr, xte, yte, seed, ops, population=POPULATION, generations=GENERATIONS):
    """Operon on one thread with `population` x `generations` (at most that many
    evaluations) and the functions `ops` plus constants and variables: train and test R^2,
    fit seconds, evaluations, model length (tree nodes) and the model."""
    from pyoperon.sklearn import SymbolicRegressor as OperonSR

    # pyoperon 0.6.2: fit needs float32 (its FitLeastSquares rejects mixed dtypes), and
    # predict() on a C-ordered float32 array returns garbage: pass Fortran order.
    f32 = lambda a: np.asfortranarray(a, dtype=np.float32)  # noqa: E731
    m = OperonSR(population_size=population, generations=generations,
                 max_evaluations=population * generations,
                 allowed_symbols=",".join(ops) + ",constant,variable",
                 n_threads=1, random_state=seed)
    t0 = time.perf_counter()
    m.fit(f32(xtr), ytr.astype(np.float32))
    secs = time.perf_counter() - t0
    st = m.stats_
    return dict(r2_train=r2(ytr, m.predict(f32(xtr))), r2_test=r2(yte, m.predict(f32(xte))),
                seconds=secs, evaluations=st["evaluation_count"], size=st["model_length"],
                expression=m.get_model_string(m.model_, 4))


def run_evojit(evojit, problem, seed, out, extra, work):
    cmd = [evojit, "regress", "--seed", str(seed), "--json", "--out", str(out)]
    if problem == "friedman1-10k":
        d = work / "data" / "friedman1-10k"
        cmd += ["--data", str(d / "train.csv"), "--target", "target", "--test", str(d / "test.csv")]
    else:
        cmd += ["--problem", problem]
    cmd += extra
    t0 = time.perf_counter()
    res = subprocess.run(cmd, check=True, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    return json.loads(res.stdout), wall, cmd


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--evojit", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--problems", default=",".join(PROBLEMS))
    ap.add_argument("--tools", default="evojit-default,evojit-matched,operon,gplearn")
    args = ap.parse_args()
    evojit = str(Path(args.evojit).resolve())
    work = Path(args.work).resolve()
    work.mkdir(parents=True, exist_ok=True)
    make_data.main(work / "data" / "friedman1-10k")
    seeds = [int(s) for s in args.seeds.split(",")]
    tools = args.tools.split(",")

    from gplearn.genetic import SymbolicRegressor as GplearnSR
    import pyoperon.sklearn  # noqa: F401  (run_operon's; fail now rather than mid-way)

    rows = []
    runs_csv = work / "runs.csv"
    with open(runs_csv, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()

        def emit(row):
            rows.append(row)
            w.writerow(row)
            fh.flush()
            print(f"{row['problem']:14s} seed {row['seed']} {row['tool']:15s} "
                  f"test R2 {row['r2_test']:.4f}  train R2 {row['r2_train']:.4f}  "
                  f"{row['seconds']:7.2f} s  size {row['size']}", flush=True)

        for problem in args.problems.split(","):
            for seed in seeds:
                base = work / "runs" / problem / str(seed)
                configs = {
                    # all defaults: ops add,sub,mul; 200 generations of 1000; all cores; stops at train R2 >= 0.9999
                    "evojit-default": [],
                    # matched: 1 thread, same population/generations/function set as Operon, no early stop
                    "evojit-matched": ["--threads", "1", "--population", str(POPULATION),
                                       "--generations", str(GENERATIONS), "--ops", ",".join(OPS),
                                       "--target-r2", "1"],
                }
                data_dir = None
                for tool in ("evojit-default", "evojit-matched"):
                    # evojit-default always runs first: its train.csv/test.csv are the data for all tools
                    if tool not in tools and not (tool == "evojit-default" and data_dir is None):
                        continue
                    out = base / tool
                    res, wall, _ = run_evojit(evojit, problem, seed, out, configs[tool], work)
                    if data_dir is None:
                        data_dir = out
                    else:  # same problem + seed: the data must be identical
                        for f in ("train.csv", "test.csv"):
                            assert (out / f).read_bytes() == (data_dir / f).read_bytes(), (problem, seed, f)
                    if tool not in tools:
                        continue
                    emit(dict(problem=problem, seed=seed, tool=tool,
                              **evojit_r2(evojit, res["model"], out),
                              seconds=res["seconds"], wall_seconds=wall, evaluations=res["evaluations"],
                              size=res["effective_length"], size_kind="effective instructions",
                              tree_nodes=tree_nodes(res["expression"]),
                              threads=1 if "--threads" in configs[tool] else os.cpu_count(),
                              expression=res["expression"]))

                _, Xtr, ytr = load(data_dir / "train.csv")
                _, Xte, yte = load(data_dir / "test.csv")

                if "operon" in tools:
                    o = run_operon(Xtr, ytr, Xte, yte, seed, OPS)
                    emit(dict(problem=problem, seed=seed, tool="operon", **o, wall_seconds=o["seconds"],
                              size_kind="tree nodes", tree_nodes=o["size"], threads=1))

                if "gplearn" in tools:
                    g = GplearnSR(population_size=POPULATION, generations=GPLEARN_GENERATIONS,
                                  function_set=tuple(OPS), n_jobs=1, random_state=seed)
                    t0 = time.perf_counter()
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        g.fit(Xtr, ytr)
                        ptr, pte = g.predict(Xtr), g.predict(Xte)
                    secs = time.perf_counter() - t0
                    emit(dict(problem=problem, seed=seed, tool="gplearn",
                              r2_train=r2(ytr, ptr), r2_test=r2(yte, pte),
                              seconds=secs, wall_seconds=secs,
                              evaluations=POPULATION * GPLEARN_GENERATIONS,
                              size=g._program.length_, size_kind="tree nodes", tree_nodes=g._program.length_,
                              threads=1, expression=str(g._program)))
    print(f"wrote {runs_csv}")


if __name__ == "__main__":
    main()
