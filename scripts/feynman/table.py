"""One markdown table of several runner results (test R² and size per problem, solved counts),
e.g. candidate evojit settings side by side: python table.py NAME=DIR [NAME=DIR ...].
Operon's column comes from the first DIR that ran it."""
import json
import statistics
import sys
from pathlib import Path

SOLVED_R2 = 0.999


def main():
    sets = [(a.split("=", 1)[0], json.loads((Path(a.split("=", 1)[1]) / "results.json").read_text()))
            for a in sys.argv[1:]]
    cols = [(name, r, "evojit") for name, r in sets]
    operon = next(((n, r) for n, r in sets if any(x["tool"] == "operon" for x in r["runs"])), None)
    if operon:
        cols.append(("Operon", operon[1], "operon"))
    problems = list(dict.fromkeys(x["problem"] for _, r in sets for x in r["runs"]))

    def runs(r, tool, p=None):
        return [x for x in r["runs"] if x["tool"] == tool and (p is None or x["problem"] == p)]

    print("| problem | " + " | ".join(n for n, _, _ in cols) + " |")
    print("| --- |" + " ---: |" * len(cols))
    for p in problems:
        cells = []
        for _, r, t in cols:
            rs = runs(r, t, p)
            r2 = statistics.median(x["r2_test"] for x in rs)
            size = statistics.median(x["size"] for x in rs if x["size"] is not None)
            mark = "**" if r2 >= SOLVED_R2 else ""
            cells.append(f"{mark}{r2:.4f}{mark} / {size:.0f}")
        print(f"| {p} | " + " | ".join(cells) + " |")
    solved = [sum(x["r2_test"] >= SOLVED_R2 for x in runs(r, t)) for _, r, t in cols]
    total = [len(runs(r, t)) for _, r, t in cols]
    print("| solved | " + " | ".join(f"{s}/{n}" for s, n in zip(solved, total)) + " |")
    sizes = [statistics.median(x["size"] for x in runs(r, t) if x["size"] is not None)
             for _, r, t in cols]
    print("| median size | " + " | ".join(f"{s:.0f}" for s in sizes) + " |")
    evals = [statistics.median(x["evaluations"] for x in runs(r, t)) for _, r, t in cols]
    print("| median evaluations | " + " | ".join(f"{e:.0f}" for e in evals) + " |")
    for name, r in sets:
        m = r["meta"]
        print(f"\n{name}: `{m['evojit_args'] or '(defaults)'}`, budget {m['budget']} s, seeds "
              f"{m['seeds']}; uptime before `{m['uptime_before']}`, after `{m.get('uptime_after')}`",
              end="")
    print()


if __name__ == "__main__":
    main()
