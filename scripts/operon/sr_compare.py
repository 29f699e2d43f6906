"""Linear GP vs tree GP (evojit) vs Operon on evojit's built-in problems, one budget for all.

Every run: one thread, population 1000, 50 generations (about 50,000 evaluations), function
set add, sub, mul, aq, sin, cos plus constants and the variables, no early stop. All three
tools train and test on the very CSV files that `evojit regress` writes for the problem and
seed; test R^2 is computed here, in float64, with one function for all tools, from each
tool's predictions (evojit's through `evojit eval`, which runs linear and tree models).

Usage: python sr_compare.py [--seeds 1] [--problems koza-1,...] [--work target/sr-compare]
Prints a markdown table (median over seeds per problem and tool) and writes WORK/runs.csv.
"""
import argparse
import csv
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts" / "compare"))
from compare import evojit_r2, load, run_evojit, run_operon  # noqa: E402

POPULATION, GENERATIONS = 1000, 50
OPS = ["add", "sub", "mul", "aq", "sin", "cos"]
TOOLS = ["linear", "tree", "operon"]


def builtin_problems(evojit):
    out = subprocess.run([evojit, "list"], check=True, capture_output=True, text=True).stdout
    rows = [line.split() for line in out.splitlines()[1:] if line.strip()]
    return [r[0] for r in rows if r[1] == "f32"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--evojit", default=str(ROOT / "target" / "release" / "evojit"))
    ap.add_argument("--work", default=str(ROOT / "target" / "sr-compare"))
    ap.add_argument("--seeds", default="1")
    ap.add_argument("--problems", default="")
    args = ap.parse_args()
    evojit, work = args.evojit, Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    problems = args.problems.split(",") if args.problems else builtin_problems(evojit)
    seeds = [int(s) for s in args.seeds.split(",")]
    import pyoperon.sklearn  # noqa: F401  (run_operon's; fail now rather than mid-way)

    common = ["--threads", "1", "--population", str(POPULATION), "--generations", str(GENERATIONS),
              "--ops", ",".join(OPS), "--target-r2", "1"]
    rows = []
    started = time.perf_counter()
    with open(work / "runs.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["problem", "seed", "tool", "r2_train", "r2_test",
                                           "seconds", "evaluations", "size"])
        w.writeheader()
        for problem in problems:
            for seed in seeds:
                base = work / "runs" / problem / str(seed)
                data_dir = None
                for tool in ("linear", "tree"):
                    out = base / tool
                    res, _, _ = run_evojit(evojit, problem, seed, out,
                                           common + ["--representation", tool], work)
                    if data_dir is None:
                        data_dir = out
                    else:  # same problem and seed: the same data
                        for f in ("train.csv", "test.csv"):
                            assert (out / f).read_bytes() == (data_dir / f).read_bytes(), (problem, f)
                    rows.append(dict(
                        problem=problem, seed=seed, tool=tool, **evojit_r2(evojit, res["model"], out),
                        seconds=res["seconds"], evaluations=res["evaluations"],
                        size=res["effective_length"] if tool == "linear" else res["length"]))
                    w.writerow(rows[-1])
                _, xtr, ytr = load(data_dir / "train.csv")
                _, xte, yte = load(data_dir / "test.csv")
                o = run_operon(xtr, ytr, xte, yte, seed, OPS, POPULATION, GENERATIONS)
                rows.append(dict(problem=problem, seed=seed, tool="operon",
                                 **{k: o[k] for k in ("r2_train", "r2_test", "seconds", "evaluations",
                                                      "size")}))
                w.writerow(rows[-1])
                fh.flush()
                print(f"{problem} seed {seed}: " + ", ".join(
                    f"{r['tool']} {r['r2_test']:.4f} ({r['seconds']:.2f} s)"
                    for r in rows if r["problem"] == problem and r["seed"] == seed),
                    file=sys.stderr, flush=True)

    med = lambda k, p, t: statistics.median(  # noqa: E731
        r[k] for r in rows if r["problem"] == p and r["tool"] == t)
    print(f"seeds {args.seeds}; median over seeds; one thread each; "
          f"{POPULATION} x {GENERATIONS} generations; ops {','.join(OPS)}")
    print()
    print("| problem | " + " | ".join(f"{t} test R²" for t in TOOLS) + " | "
          + " | ".join(f"{t} s" for t in TOOLS) + " | " + " | ".join(f"{t} size" for t in TOOLS) + " |")
    print("| --- |" + " ---: |" * (3 * len(TOOLS)))
    for p in problems:
        cells = [f"{med('r2_test', p, t):.4f}" for t in TOOLS]
        cells += [f"{med('seconds', p, t):.2f}" for t in TOOLS]
        cells += [f"{med('size', p, t):.0f}" for t in TOOLS]
        print(f"| {p} | " + " | ".join(cells) + " |")
    wins = {t: 0 for t in TOOLS}
    for p in problems:
        best = max(med("r2_test", p, t) for t in TOOLS)
        for t in TOOLS:  # ties (within 1e-4) count for each
            wins[t] += med("r2_test", p, t) >= best - 1e-4
    total = {t: sum(med("seconds", p, t) for p in problems) for t in TOOLS}
    print()
    print("best test R² (within 1e-4) on: " + ", ".join(f"{t} {wins[t]}" for t in TOOLS)
          + f" of {len(problems)} problems; total seconds: "
          + ", ".join(f"{t} {total[t]:.1f}" for t in TOOLS))
    print(f"(wall {time.perf_counter() - started:.0f} s for the whole comparison)")


if __name__ == "__main__":
    main()
