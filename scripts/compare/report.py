"""Summarise runs.csv (from compare.py) as Markdown tables: medians over seeds."""
import csv
import statistics
import sys
from collections import defaultdict

TOOLS = ["evojit-default", "evojit-matched", "operon", "gplearn"]


def med(xs):
    return statistics.median(xs) if xs else float("nan")


def fmt_r2(x):
    return "-inf" if x == float("-inf") else f"{x:.4f}"


def main(path):
    rows = list(csv.DictReader(open(path)))
    by = defaultdict(list)
    problems = []
    for r in rows:
        if r["problem"] not in problems:
            problems.append(r["problem"])
        by[(r["problem"], r["tool"])].append(r)
    seeds = sorted({int(r["seed"]) for r in rows})
    print(f"Medians over seeds {seeds[0]}..{seeds[-1]} ({len(seeds)} runs per cell). "
          "'hits' = runs with test R² ≥ 0.999. Size: evojit = effective instructions "
          "(tree nodes of its printed, expanded expression in brackets); Operon, gplearn = tree nodes.\n")
    ratio_rows = []
    for p in problems:
        print(f"### {p}\n")
        print("| tool | test R² | train R² | hits | seconds | size | evaluations | threads |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|")
        secs = {}
        for t in TOOLS:
            rs = by.get((p, t))
            if not rs:
                continue
            te = [float(r["r2_test"]) for r in rs]
            tr = [float(r["r2_train"]) for r in rs]
            s = [float(r["seconds"]) for r in rs]
            secs[t] = med(s)
            size = med([float(r["size"]) for r in rs])
            nodes = med([float(r["tree_nodes"]) for r in rs])
            size_s = f"{size:.0f} [{nodes:.0f}]" if t.startswith("evojit") else f"{size:.0f}"
            ev = med([float(r["evaluations"]) for r in rs])
            hits = sum(x >= 0.999 for x in te)
            print(f"| {t} | {fmt_r2(med(te))} | {fmt_r2(med(tr))} | {hits}/{len(rs)} | {med(s):.2f} | "
                  f"{size_s} | {ev:,.0f} | {rs[0]['threads']} |")
        print()
        if "evojit-matched" in secs and "operon" in secs:
            ratio_rows.append((p, secs["operon"] / secs["evojit-matched"],
                               secs.get("gplearn", float("nan")) / secs["evojit-matched"]))
    print("### Wall-time ratios, same budget (median seconds of the peer / median seconds of evojit-matched)\n")
    print("| problem | Operon / evojit-matched (both 50k evaluations, 1 thread) | gplearn (20k evaluations) / evojit-matched (50k) |")
    print("|---|---:|---:|")
    for p, a, b in ratio_rows:
        print(f"| {p} | {a:.2f} | {b:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1])
