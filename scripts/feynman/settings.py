"""Side-by-side comparison of `evojit regress` settings on Feynman problems (docs/feynman.md).

For every problem and seed, every setting runs once (`--threads 1 --time-limit BUDGET`), JOBS
processes at a time, the settings of one problem and seed interleaved so that they share the
machine's load alike. Per run: test R² (evojit's own, f32 predictions), time to solution
(wall, from log.ndjson as run.py computes it, fit_seconds included), user CPU seconds of the
whole process, generations. Prints one table per setting and a summary.

Usage: python settings.py --evojit BIN --problems feynman-I.12.2,... --seeds 1,2,3
                          --budget 30 --jobs 2 --work DIR -- "ARGS A" "ARGS B" ...
"""
import argparse
import json
import shlex
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

SOLVED_R2 = 0.999


def one(a, problem, seed, k, args):
    out = Path(a.work) / problem / str(seed) / str(k)
    cmd = [a.evojit, "regress", "--problem", problem, "--seed", str(seed), "--threads", "1",
           "--time-limit", str(a.budget), "--json", "--out", str(out)] + shlex.split(args)
    t0 = time.perf_counter()
    # /usr/bin/time gives the child's own user seconds, whatever else this script runs.
    p = subprocess.run(["/usr/bin/time", "-f", "%U"] + cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"{problem} {seed} [{args}] failed:\n{p.stderr}")
    res = json.loads(p.stdout)
    user = float(p.stderr.strip().splitlines()[-1])
    tts = res["seconds"]
    for line in (out / "log.ndjson").read_text().splitlines():
        rec = json.loads(line)
        if "seconds" in rec and rec["best"] <= res["error"]:
            tts = min(rec["seconds"], res["seconds"])
            break
    tts += res.get("fit_seconds", 0.0)
    return dict(problem=problem, seed=seed, setting=k, r2_test=res["r2_test"] or 0.0,
                tts=tts, user=user, wall=wall, generations=res["generations"],
                stop=res["stop"], length=res["length"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--evojit", default="target/release/evojit")
    ap.add_argument("--problems", required=True)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--budget", type=float, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--work", default="target/feynman-settings")
    ap.add_argument("settings", nargs="+", help="flag strings, one per setting ('' = defaults)")
    a = ap.parse_args()
    a.evojit = str(Path(a.evojit).resolve())
    up0 = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    jobs = [(p, int(s), k, args) for p in a.problems.split(",") for s in a.seeds.split(",")
            for k, args in enumerate(a.settings)]
    with ThreadPoolExecutor(a.jobs) as ex:
        rows = list(ex.map(lambda j: one(a, *j), jobs))
    up1 = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    for r in rows:
        print(f"{r['problem']:17s} s{r['seed']} [{r['setting']}] R2 {r['r2_test']:.5f} "
              f"tts {r['tts']:6.2f} user {r['user']:6.2f} gen {r['generations']:4d} "
              f"{r['stop']} len {r['length']}")
    print(f"uptime before: {up0}\nuptime after: {up1}")
    for k, args in enumerate(a.settings):
        rs = [r for r in rows if r["setting"] == k]
        solved = [r for r in rs if r["r2_test"] >= SOLVED_R2]
        med = lambda xs: statistics.median(xs) if xs else float("nan")  # noqa: E731
        print(f"[{k}] `{args or '(defaults)'}`: solved {len(solved)}/{len(rs)}, median tts "
              f"(solved) {med([r['tts'] for r in solved]):.2f} s, median user (solved) "
              f"{med([r['user'] for r in solved]):.2f} s, total user "
              f"{sum(r['user'] for r in rs):.1f} s")
    Path(a.work).mkdir(parents=True, exist_ok=True)
    (Path(a.work) / "settings.json").write_text(json.dumps(dict(settings=a.settings, rows=rows,
                                                                uptime=[up0, up1]), indent=1))


if __name__ == "__main__":
    main()
