"""evojit vs Operon on the 16 built-in Feynman problems (docs/feynman.md).

Every run: one thread, the same wall-time budget (--budget seconds), both tools on the very
CSV files that `evojit regress` writes for the problem and seed. Each tool stops at training
R^2 >= --target-r2 (evojit: its own `--target-r2`; Operon: a generation callback that ends the
run once the best individual's training R^2 reaches it) or at the budget. Test R^2 is
computed here in float64 with one function for both tools (evojit's predictions through
`evojit eval`, i.e. the exact program).

Time to solution: the wall time from the start of the search until the model that is finally
reported was first reached (the first generation whose best equals the final best: evojit's
log.ndjson `seconds`, Operon's callback clock); a run that stops early at the target reached
it at the stop. Process start and data loading are outside both clocks.

Model size: tree nodes of the simplified expression, counted the same way for both tools:
the printed expression (evojit's `simplified` if the binary writes one, else `expression`;
Operon's infix string) is parsed with sympy (which folds constants and collects like terms
as it builds) and every node of the resulting expression tree is counted
(sympy.preorder_traversal): x/y is Mul(x, Pow(y, -1)), 5 nodes.

Usage: python run.py [--problems feynman-I.6.2,...] [--seeds 1,2,3] [--budget 30]
                     [--evojit-args "--representation tree"] [--sequential]
Writes WORK/results.json and WORK/results.md (WORK default target/feynman).
"""
import argparse
import json
import os
import platform
import shlex
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts" / "compare"))
from compare import evojit_predict, load, r2  # noqa: E402

OPERON_SYMBOLS = "add,sub,mul,div,sin,cos,exp,log,sqrt"
SOLVED_R2 = 0.999


def uptime():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def feynman_problems(evojit):
    out = subprocess.run([evojit, "list"], check=True, capture_output=True, text=True).stdout
    return [l.split()[0] for l in out.splitlines()[1:] if l.startswith("feynman-")]


def sympy_nodes(expr, names):
    """Nodes of `expr` as sympy builds it (see the module doc); None if it does not parse."""
    import sympy
    from sympy.parsing.sympy_parser import parse_expr

    if not expr or expr.startswith("#"):
        return None
    local = {n: sympy.Symbol(n) for n in names}
    local.update(Abs=sympy.Abs, sqrt=sympy.sqrt, exp=sympy.exp, log=sympy.log,
                 sin=sympy.sin, cos=sympy.cos)
    try:
        e = parse_expr(expr.replace("^", "**"), local_dict=local)
    except Exception:  # noqa: BLE001 - an unparsable string has no size
        return None
    return sum(1 for _ in sympy.preorder_traversal(e))


# ---------------------------------------------------------------- evojit


def evojit_cmd(a, problem, seed, out):
    cmd = [a.evojit, "regress", "--problem", problem, "--seed", str(seed), "--threads", "1",
           "--time-limit", str(a.budget), "--target-r2", str(a.target_r2), "--json",
           "--out", str(out)]
    return cmd + shlex.split(a.evojit_args)


def evojit_finish(a, proc_out, out, names):
    res = json.loads(proc_out)
    error, tts = res["error"], res["seconds"]
    log = out / "log.ndjson"
    if log.exists():
        for line in log.read_text().splitlines():
            rec = json.loads(line)
            if "seconds" in rec and rec["best"] <= error:
                tts = min(rec["seconds"], res["seconds"])
                break
    # The model is chosen (and pruned) after the search stops: that time counts too.
    tts += res.get("fit_seconds", 0.0)
    _, _, ytr = load(out / "train.csv")
    _, _, yte = load(out / "test.csv")
    expr = res.get("simplified") or res.get("expression") or ""
    return dict(r2_train=r2(ytr, evojit_predict(a.evojit, res["model"], out / "train.csv")),
                r2_test=r2(yte, evojit_predict(a.evojit, res["model"], out / "test.csv")),
                seconds=res["seconds"], time_to_solution=tts, evaluations=res["evaluations"],
                stop=res["stop"], expression=expr, size=sympy_nodes(expr, names))


# ---------------------------------------------------------------- Operon


class _Stop(Exception):
    pass


def operon_worker(data_dir, seed, budget, target_r2, symbols, population, out_json):
    """One Operon run on DATA_DIR/{train,test}.csv; writes its row to OUT_JSON."""
    from importlib.metadata import version

    import pyoperon.sklearn as sk

    names, xtr, ytr = load(Path(data_dir) / "train.csv")
    _, xte, yte = load(Path(data_dir) / "test.csv")
    real = sk.op.GeneticProgrammingAlgorithm
    trace = []  # (seconds, best training R^2) per generation

    class Timed:
        """GeneticProgrammingAlgorithm with a per-generation clock and the target stop: an
        exception raised in Operon's report callback ends Run, and fit then reports the best
        model as after a normal end."""

        def __init__(self, *args):
            self._gp = real(*args)

        def Run(self, rng, _callback, threads, warm):  # noqa: N802 - Operon's name
            t0 = time.perf_counter()

            def report():
                best = -self._gp.BestModel.GetFitness(0)  # the r2 objective is -R^2
                trace.append((time.perf_counter() - t0, best))
                if best >= target_r2:
                    raise _Stop()

            try:
                self._gp.Run(rng, report, threads, warm)
            except _Stop:
                pass

        def __getattr__(self, k):
            return getattr(self._gp, k)

    sk.op.GeneticProgrammingAlgorithm = Timed
    f32 = lambda v: np.asfortranarray(v, dtype=np.float32)  # noqa: E731 (docs/comparison.md)
    m = sk.SymbolicRegressor(population_size=population, allowed_symbols=symbols
                             + ",constant,variable", n_threads=1, random_state=seed,
                             max_time=max(1, int(budget)), max_evaluations=10**12,
                             generations=10**9)
    t0 = time.perf_counter()
    m.fit(f32(xtr), ytr.astype(np.float32))
    secs = time.perf_counter() - t0
    final = trace[-1][1] if trace else float("nan")
    tts = next((t for t, b in trace if b >= final), secs)
    expr = m.get_model_string(m.model_, 6, names)
    row = dict(r2_train=r2(ytr, m.predict(f32(xtr))), r2_test=r2(yte, m.predict(f32(xte))),
               seconds=secs, time_to_solution=tts, evaluations=m.stats_["evaluation_count"],
               stop="solved" if final >= target_r2 else "time-limit", expression=expr,
               size=sympy_nodes(expr, names), version=version("pyoperon"))
    Path(out_json).write_text(json.dumps(row))


def operon_cmd(a, data_dir, seed, out_json):
    return [sys.executable, __file__, "--operon-worker", str(data_dir), str(seed), str(a.budget),
            str(a.target_r2), a.operon_symbols, str(a.operon_population), str(out_json)]


# ---------------------------------------------------------------- table


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def fmt(v, spec):
    return "–" if v is None else format(v, spec)


def summarise(rows, problems, tools):
    per = {}
    for p in problems:
        for t in tools:
            rs = [r for r in rows if r["problem"] == p and r["tool"] == t]
            solved = [r for r in rs if r["r2_test"] >= SOLVED_R2]
            per[(p, t)] = dict(runs=len(rs), solved=len(solved),
                               tts=median([r["time_to_solution"] for r in solved]),
                               size=median([r["size"] for r in rs]),
                               r2=median([r["r2_test"] for r in rs]))
    both = [p for p in problems if all(per[(p, t)]["solved"] for t in tools)]
    total = {t: sum(per[(p, t)]["solved"] for p in problems) for t in tools}
    ratio = None
    if len(tools) == 2 and both:
        ratio = median([per[(p, tools[0])]["tts"] / max(per[(p, tools[1])]["tts"], 1e-9)
                        for p in both])
    return per, both, total, ratio


def markdown(meta, rows, problems, tools):
    per, both, total, ratio = summarise(rows, problems, tools)
    runs = len(rows) // max(len(tools), 1)
    out = [f"Feynman benchmark: {len(problems)} problems × seeds {meta['seeds']}, budget "
           f"{meta['budget']} s per run, one thread each, {meta['mode']}; solved = test R² ≥ "
           f"{SOLVED_R2}; time to solution: median over solved runs; size: sympy nodes of the "
           f"simplified expression, median over all runs.", "",
           f"evojit `{meta['evojit_version']}` ({meta['git']}) args `{meta['evojit_args'] or '(defaults)'}`; "
           f"Operon pyoperon {meta['operon_version']} population {meta['operon_population']} "
           f"symbols `{meta['operon_symbols']}`.", "",
           f"uptime before: `{meta['uptime_before']}`; after: `{meta['uptime_after']}`", "",
           "| problem | " + " | ".join(f"{t} solved | {t} s | {t} size | {t} test R²"
                                      for t in tools) + " |",
           "| --- |" + " ---: | ---: | ---: | ---: |" * len(tools)]
    for p in problems:
        cells = []
        for t in tools:
            c = per[(p, t)]
            cells += [f"{c['solved']}/{c['runs']}", fmt(c["tts"], ".2f"), fmt(c["size"], ".0f"),
                      fmt(c["r2"], ".4f")]
        out.append(f"| {p} | " + " | ".join(cells) + " |")
    out.append("")
    out.append("solved runs: " + ", ".join(f"{t} {total[t]}/{runs}" for t in tools)
               + "; median size over all runs: " + ", ".join(
                   f"{t} {fmt(median([r['size'] for r in rows if r['tool'] == t]), '.0f')}"
                   for t in tools))
    if ratio is not None:
        out.append(f"median over the {len(both)} problems both solve of the time-to-solution "
                   f"ratio {tools[0]}/{tools[1]}: {ratio:.3f}")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------- main


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--operon-worker":
        d, seed, budget, target, symbols, pop, out = sys.argv[2:9]
        operon_worker(d, int(seed), float(budget), float(target), symbols, int(pop), out)
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--evojit", default=str(ROOT / "target" / "release" / "evojit"))
    ap.add_argument("--work", default=str(ROOT / "target" / "feynman"))
    ap.add_argument("--problems", default="", help="comma-separated (default: all feynman-*)")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--budget", type=float, default=30.0, help="wall seconds per run")
    ap.add_argument("--target-r2", type=float, default=0.9999)
    ap.add_argument("--evojit-args", default="", help="extra `evojit regress` flags")
    ap.add_argument("--tools", default="evojit,operon")
    ap.add_argument("--operon-symbols", default=OPERON_SYMBOLS)
    ap.add_argument("--operon-population", type=int, default=1000)
    ap.add_argument("--sequential", action="store_true",
                    help="run the two tools one after the other (default: side by side, one "
                         "core each)")
    a = ap.parse_args()
    a.evojit = str(Path(a.evojit).resolve())
    work = Path(a.work).resolve()
    work.mkdir(parents=True, exist_ok=True)
    problems = a.problems.split(",") if a.problems else feynman_problems(a.evojit)
    seeds = [int(s) for s in a.seeds.split(",")]
    tools = a.tools.split(",")
    meta = dict(budget=a.budget, seeds=a.seeds, evojit_args=a.evojit_args,
                operon_symbols=a.operon_symbols, operon_population=a.operon_population,
                mode="the two tools run sequentially" if a.sequential else
                "the two tools side by side (one core each)", uptime_before=uptime(),
                evojit_version=subprocess.run([a.evojit, "--version"], capture_output=True,
                                              text=True).stdout.strip(),
                git=subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                                   capture_output=True, text=True).stdout.strip(),
                python=platform.python_version(), operon_version="")
    rows = []
    started = time.perf_counter()
    for problem in problems:
        for seed in seeds:
            base = work / "runs" / problem / str(seed)
            data = base / "data"
            # The data of the problem and seed, written once by a minimal evojit run.
            subprocess.run([a.evojit, "regress", "--problem", problem, "--seed", str(seed),
                            "--threads", "1", "--population", "4", "--generations", "1",
                            "--out", str(data)], check=True, capture_output=True)
            names, _, _ = load(data / "train.csv")
            procs = {}
            for t in tools:
                if t == "evojit":
                    cmd = evojit_cmd(a, problem, seed, base / "evojit")
                elif t == "operon":
                    cmd = operon_cmd(a, data, seed, base / "operon.json")
                else:
                    sys.exit(f"--tools: unknown tool '{t}' (allowed: evojit, operon)")
                procs[t] = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                            text=True)
                if a.sequential:
                    procs[t].wait()
            for t, proc in procs.items():
                out, err = proc.communicate()
                if proc.returncode != 0:
                    sys.exit(f"{problem} seed {seed} {t} failed ({proc.returncode}):\n{err}")
                if t == "evojit":
                    row = evojit_finish(a, out, base / "evojit", names)
                else:
                    row = json.loads((base / "operon.json").read_text())
                    meta["operon_version"] = row.pop("version", "") or meta["operon_version"]
                row.update(problem=problem, seed=seed, tool=t)
                rows.append(row)
                print(f"{problem:18s} seed {seed} {t:7s} test R² {row['r2_test']:.5f} "
                      f"tts {row['time_to_solution']:6.2f} s of {row['seconds']:6.2f} s "
                      f"size {row['size']}", file=sys.stderr, flush=True)
            (work / "results.json").write_text(json.dumps(dict(meta=meta, runs=rows), indent=1))
    meta["uptime_after"] = uptime()
    meta["wall_seconds"] = time.perf_counter() - started
    if not meta["operon_version"]:
        meta["operon_version"] = "(not run)"
    md = markdown(meta, rows, problems, tools)
    (work / "results.json").write_text(json.dumps(dict(meta=meta, runs=rows), indent=1))
    (work / "results.md").write_text(md)
    print(md)


if __name__ == "__main__":
    main()
