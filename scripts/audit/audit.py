#!/usr/bin/env python3
"""A hostile user's audit of the `evojit` binary: bad files, bad flags, bad data, damaged
results folders, killed runs and thread counts, across every subcommand and family.

Each attack runs the release binary under `timeout` and records the exit code, the first
line of stderr and whether it panicked. An attack passes when it meets its expectation:
`user` (exit 2, one `error:` line, no panic), `ok` (exit 0), `nopanic` (any exit but no
panic or signal), `same` (two logs byte-identical).

    python3 scripts/audit/audit.py                 # everything, ~10-20 min on 2 busy cores
    python3 scripts/audit/audit.py --only csv,cli  # some groups
    python3 scripts/audit/audit.py --list          # the groups

Results: a markdown table on stdout and `OUT/results.json` (default OUT: /tmp/evojit-audit).
Not for CI (it is slow); the regression tests of what it found live in robots/tests/.
"""

import argparse
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXP = ROOT / "robots" / "experiments"


def with_(text, overrides):
    """`text` with each `key = ...` line's value replaced (first key match per line)."""
    out = []
    for line in text.splitlines():
        key = line.split("=")[0].strip()
        if "=" in line and key in overrides:
            out.append(f"{key} = {overrides[key]}")
        else:
            out.append(line)
    return "\n".join(out) + "\n"


# Small configs per family, as the lifecycle tests make them (robots/tests/*.rs).
SMALL = {
    "khepera-direct.toml": {"duration_min": "1.0", "checkpoint_every_min": "0.25"},
    "khepera-memory.toml": {
        "duration_min": "0.6",
        "population": "400",
        "tournaments_per_period": "40",
        "batch": "20",
        "checkpoint_every_min": "0.2",
    },
    "boxpush-gp.toml": {
        "population": "60",
        "generations": "4",
        "trials": "12",
        "fresh_trials": "20",
        "checkpoint_every": "1",
    },
    "subsumption.toml": {
        "checkpoint_every": "2",
        "population": "60",
        "generations": "4",
        "ramp": "2",
        "maps": "20",
    },
    "sbot-light.toml": {
        "num_generations": "3",
        "population_size": "6",
        "num_evaluations": "4",
        "num_iterations": "40",
        "fresh_trials": "8",
        "dump_pop_genome_frequency": "2",
    },
}
SMALL["subsumption-direct.toml"] = SMALL["subsumption.toml"]
SMALL["subsumption-eye10.toml"] = SMALL["subsumption.toml"]
SMALL["subsumption-direct-eye10.toml"] = SMALL["subsumption.toml"]
for f in [
    "sbot-light-chase.toml",
    "sbot-obstacle.toml",
    "sbot-same-side.toml",
    "sbot-directed-minimal.toml",
    "sbot-directed-designed.toml",
    "sbot-incremental.toml",
]:
    SMALL[f] = SMALL["sbot-light.toml"]
REAL = {
    "population": "40",
    "generations": "2",
    "trials": "8",
    "chunk_steps": "100",
    "learn_steps": "250",
    "count": "3",
    "candidates": "8",
    "screen_repeats": "2",
    "test_repeats": "2",
    "straight_situations": "1",
    "straight_candidates": "4",
    "sim_steps": "3000",
}
for f in ["aibo-gprl.toml", "aibo-rlrl.toml", "hoap-gprl.toml"]:
    SMALL[f] = REAL


def small(name):
    return with_((EXP / name).read_text(), SMALL[name])


class Audit:
    def __init__(self, binary, out, jobs):
        self.bin = str(binary)
        self.out = Path(out)
        self.jobs = jobs
        self.rows = []

    def path(self, *parts):
        p = self.out.joinpath(*parts)
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def file(self, name, content):
        p = self.path("files", name)
        if isinstance(content, str):
            content = content.encode()
        p.write_bytes(content)
        return str(p)

    def fresh(self, name):
        p = self.out / "runs" / name
        shutil.rmtree(p, ignore_errors=True)
        return str(p)

    def exe(self, args, timeout=20, user=None, cwd=None):
        cmd = [self.bin] + [str(a) for a in args]
        if user:
            cmd = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"] + cmd
        t = time.time()
        try:
            p = subprocess.run(
                # Memory capped so that a huge accepted value cannot take the machine down.
                ["timeout", "-s", "KILL", str(timeout), "prlimit", "--as=4000000000"] + cmd,
                capture_output=True,
                cwd=cwd,
            )
            rc, err, outp = p.returncode, p.stderr.decode(errors="replace"), p.stdout
        except Exception as e:  # noqa: BLE001 - the audit records whatever happens
            rc, err, outp = -999, str(e), b""
        return rc, err, outp, time.time() - t

    def record(self, group, name, args, expect, rc, err, secs, note=""):
        panic = "panicked at" in err or rc == 101 or rc < 0 or rc in (134, 139)
        lines = [l for l in err.splitlines() if l.strip()]
        first = next((l for l in lines if l.startswith("error")), lines[0] if lines else "")
        timed_out = rc in (124, 137)
        if expect == "user":
            good = rc == 2 and not panic and first.startswith("error:")
        elif expect == "ok":
            good = rc == 0
        elif expect == "nopanic":
            good = not panic and not timed_out
        elif expect == "same":
            good = note == "same"
        else:
            good = False
        row = {
            "group": group,
            "attack": name,
            "args": " ".join(str(a) for a in args),
            "expect": expect,
            "rc": rc,
            "panic": panic,
            "message": first[:300],
            "seconds": round(secs, 2),
            "pass": good,
            "note": note,
        }
        self.rows.append(row)
        mark = "ok  " if good else "FAIL"
        print(f"{mark} [{group}] {name}: rc={rc} {first[:160]} {note}", file=sys.stderr, flush=True)
        return row

    def attack(self, group, name, args, expect="user", timeout=20, user=None, cwd=None):
        rc, err, _, secs = self.exe(args, timeout, user, cwd)
        return self.record(group, name, args, expect, rc, err, secs)

    def many(self, items):
        """Runs (group, name, args, expect, timeout) items in parallel."""
        with ThreadPoolExecutor(self.jobs) as pool:
            futs = [
                (it, pool.submit(self.exe, it[2], it[4] if len(it) > 4 else 20)) for it in items
            ]
            for it, f in futs:
                rc, err, _, secs = f.result()
                self.record(it[0], it[1], it[2], it[3], rc, err, secs)


# --- groups -----------------------------------------------------------------------------


def g_toml(a):
    """Malformed experiment files, every family."""
    items = []
    for name in sorted(SMALL):
        text = small(name)
        stem = name[:-5]
        out = a.fresh("toml-" + stem)
        cases = {
            "truncated": text[: len(text) // 2].rsplit("\n", 1)[0] + "\nxx = [1,",
            "non-utf8": text.encode()[:40] + b"\xff\xfe" + text.encode()[40:],
            "empty": "",
            "unknown-field": text + "\nbogus_field = 1\n",
            "no-experiment": "\n".join(l for l in text.splitlines() if not l.startswith("experiment ")),
            "experiment-int": re.sub(r'^experiment = .*$', "experiment = 3", text, count=1, flags=re.M),
            "experiment-unknown": re.sub(r'^experiment = .*$', 'experiment = "nope"', text, count=1, flags=re.M),
            "duplicate-key": text.replace("seed = 1", "seed = 1\nseed = 2", 1),
            "wrong-type": re.sub(r"^seed = 1", 'seed = "one"', text, count=1, flags=re.M),
            "seed-negative": re.sub(r"^seed = 1", "seed = -1", text, count=1, flags=re.M),
        }
        for case, content in cases.items():
            f = a.file(f"{stem}-{case}.toml", content)
            items.append(("toml", f"{stem}: {case}", ["run", f, "--out", out], "user"))
    items.append(("toml", "missing file", ["run", "/nonexistent.toml"], "user"))
    items.append(("toml", "a folder as file", ["run", str(EXP)], "user"))
    items.append(("toml", "batch: missing file", ["batch", "/nonexistent.toml", "--seeds", "1"], "user"))
    a.many(items)


NUM = re.compile(r"^(\s*)([A-Za-z_][A-Za-z0-9_]*)(\s*=\s*)(-?[0-9][0-9_]*(\.[0-9]+)?([eE][-+]?[0-9]+)?)(\s*(#.*)?)$")


def numeric_lines(text):
    for i, line in enumerate(text.splitlines()):
        m = NUM.match(line)
        if m:
            yield i, m


def table_of(lines, i):
    for l in reversed(lines[:i]):
        s = l.strip()
        if s.startswith("["):
            return s.split("#")[0].strip()
    return ""


def g_fields(a, files=None, values=None, timeout=25):
    """Every scalar numeric field of one file per family at 0, -1, nan, inf, huge."""
    files = files or [
        "khepera-direct.toml",
        "khepera-memory.toml",
        "boxpush-gp.toml",
        "aibo-gprl.toml",
        "hoap-gprl.toml",
        "subsumption.toml",
        "sbot-light.toml",
        "sbot-incremental.toml",
    ]
    values = values or ["0", "-1", "nan", "inf", "1e30", "99999999999"]
    items = []
    for name in files:
        text = small(name)
        lines = text.splitlines()
        stem = name[:-5]
        for i, m in numeric_lines(text):
            key = m.group(2)
            if key == "seed":
                continue
            is_int = "." not in m.group(4) and "e" not in m.group(4).lower()
            for v in values:
                if is_int and v in ("nan", "inf", "1e30"):
                    vv = v  # a float where an integer belongs: a type error
                else:
                    vv = v if not (not is_int and v == "99999999999") else "1e11"
                new = lines[:]
                new[i] = f"{m.group(1)}{key}{m.group(3)}{vv}"
                f = a.file(f"{stem}-L{i}-{key}-{v}.toml", "\n".join(new) + "\n")
                sect = table_of(lines, i)
                out = a.fresh(f"field-{stem}-L{i}-{v}")
                items.append(
                    ("fields", f"{stem}: {sect} {key} = {vv}", ["run", f, "--out", out, "--json"], "nopanic", timeout)
                )
    a.many(items)


def g_cli(a):
    """Flags out of range, every subcommand."""
    light = a.file("light-small.toml", small("sbot-light.toml"))
    out = a.fresh("cli")
    items = [
        ("cli", "run --seed -1", ["run", light, "--seed", "-1", "--out", out], "user"),
        ("cli", "run --seed abc", ["run", light, "--seed", "abc", "--out", out], "user"),
        ("cli", "run --seed 2^64", ["run", light, "--seed", "18446744073709551616", "--out", out], "user"),
        ("cli", "run --threads 0", ["run", light, "--threads", "0", "--out", out], "user"),
        ("cli", "run --threads 5000", ["run", light, "--threads", "5000", "--out", out], "user"),
        ("cli", "run --interrupt-at 0", ["run", light, "--interrupt-at", "0", "--out", out], "user"),
        ("cli", "run --interrupt-at nan", ["run", light, "--interrupt-at", "nan", "--out", out], "user"),
        ("cli", "run --interrupt-at -1", ["run", light, "--interrupt-at=-1", "--out", out], "user"),
        ("cli", "run --bogus", ["run", light, "--bogus"], "user"),
        ("cli", "batch --seeds 5..1", ["batch", light, "--seeds", "5..1", "--out", out], "user"),
        ("cli", "batch --seeds ''", ["batch", light, "--seeds", "", "--out", out], "user"),
        ("cli", "batch --seeds 1..a", ["batch", light, "--seeds", "1..a", "--out", out], "user"),
        ("cli", "batch --seeds 1,,2", ["batch", light, "--seeds", "1,,2", "--out", out], "user"),
        ("cli", "batch --seeds 0..99999", ["batch", light, "--seeds", "0..99999", "--out", out], "user"),
        ("cli", "batch --threads 0", ["batch", light, "--threads", "0"], "user"),
        ("cli", "view --at -1", ["view", out, "--at=-1"], "user"),
        ("cli", "view --at nan", ["view", out, "--at", "nan"], "user"),
        ("cli", "resume --threads 0", ["resume", out, "--threads", "0"], "user"),
        ("cli", "regress no source", ["regress"], "user"),
        ("cli", "regress --problem nonsense", ["regress", "--problem", "nonsense"], "user"),
        ("cli", "regress --problem koza-1 --data x", ["regress", "--problem", "koza-1", "--data", "x.csv"], "user"),
        ("cli", "regress --ops nonsense", ["regress", "--problem", "koza-1", "--ops", "nonsense", "--generations", "1"], "user"),
        ("cli", "regress --ops ''", ["regress", "--problem", "koza-1", "--ops", "", "--generations", "1"], "user"),
        ("cli", "regress --ops add,add", ["regress", "--problem", "koza-1", "--ops", "add,add", "--generations", "1", "--out", a.fresh("r-addadd")], "nopanic"),
        ("cli", "regress --linear --ops sin", ["regress", "--problem", "koza-1", "--representation", "linear", "--ops", "sin", "--generations", "1", "--out", a.fresh("r-lsin")], "nopanic"),
        ("cli", "regress --machine i32 --ops sin", ["regress", "--problem", "koza-1", "--machine", "i32", "--ops", "sin", "--generations", "1"], "user"),
        ("cli", "regress --max-size 0", ["regress", "--problem", "koza-1", "--max-size", "0"], "user"),
        ("cli", "regress --max-size 1", ["regress", "--problem", "koza-1", "--max-size", "1", "--generations", "2", "--out", a.fresh("r-ms1")], "nopanic"),
        ("cli", "regress --max-depth 0", ["regress", "--problem", "koza-1", "--max-depth", "0", "--generations", "2", "--out", a.fresh("r-md0")], "nopanic"),
        ("cli", "regress --max-size 2 --max-depth 0 linear", ["regress", "--problem", "koza-1", "--representation", "linear", "--max-size", "2", "--generations", "1"], "user"),
        ("cli", "regress --max-len 0", ["regress", "--problem", "koza-1", "--max-len", "0"], "user"),
        ("cli", "regress --max-len 1", ["regress", "--problem", "koza-1", "--max-len", "1", "--generations", "2", "--out", a.fresh("r-ml1")], "nopanic"),
        ("cli", "regress --time-limit -1", ["regress", "--problem", "koza-1", "--time-limit=-1"], "user"),
        ("cli", "regress --time-limit 0", ["regress", "--problem", "koza-1", "--time-limit", "0"], "user"),
        ("cli", "regress --time-limit nan", ["regress", "--problem", "koza-1", "--time-limit", "nan"], "user"),
        ("cli", "regress --time-limit 1e300", ["regress", "--problem", "koza-1", "--time-limit", "1e300", "--generations", "1", "--out", a.fresh("r-tl")], "nopanic"),
        ("cli", "regress --generations 0", ["regress", "--problem", "koza-1", "--generations", "0"], "user"),
        ("cli", "regress --evaluations 0", ["regress", "--problem", "koza-1", "--evaluations", "0"], "user"),
        ("cli", "regress --evaluations 1", ["regress", "--problem", "koza-1", "--evaluations", "1", "--out", a.fresh("r-e1")], "nopanic"),
        ("cli", "regress --population 3", ["regress", "--problem", "koza-1", "--population", "3"], "user"),
        ("cli", "regress --population 4", ["regress", "--problem", "koza-1", "--population", "4", "--generations", "2", "--out", a.fresh("r-p4")], "nopanic"),
        ("cli", "regress --population 4 linear", ["regress", "--problem", "koza-1", "--representation", "linear", "--population", "4", "--generations", "2", "--out", a.fresh("r-p4l")], "nopanic"),
        ("cli", "regress --batch 0", ["regress", "--problem", "koza-1", "--batch", "0"], "user"),
        ("cli", "regress --batch 999999", ["regress", "--problem", "koza-1", "--batch", "999999", "--generations", "1", "--out", a.fresh("r-b")], "nopanic"),
        ("cli", "regress --train-rows 0", ["regress", "--problem", "koza-1", "--train-rows", "0"], "user"),
        ("cli", "regress --train-rows 1", ["regress", "--problem", "koza-1", "--train-rows", "1", "--generations", "1", "--out", a.fresh("r-tr1")], "nopanic"),
        ("cli", "regress --target-r2 nan", ["regress", "--problem", "koza-1", "--target-r2", "nan"], "user"),
        ("cli", "regress --target-r2 2", ["regress", "--problem", "koza-1", "--target-r2", "2"], "user"),
        ("cli", "regress --target-r2 -1e300", ["regress", "--problem", "koza-1", "--target-r2=-1e300", "--generations", "1", "--out", a.fresh("r-r2")], "nopanic"),
        ("cli", "regress --optimize-iterations 100000", ["regress", "--problem", "koza-1", "--optimize-iterations", "100000"], "user"),
        ("cli", "regress --optimize-probability 2", ["regress", "--problem", "koza-1", "--optimize-probability", "2"], "user"),
        ("cli", "regress --optimize-probability nan", ["regress", "--problem", "koza-1", "--optimize-probability", "nan"], "user"),
        ("cli", "regress --optimize-rows 1", ["regress", "--problem", "koza-1", "--optimize-rows", "1", "--generations", "2", "--out", a.fresh("r-or1")], "nopanic"),
        ("cli", "regress --front-tolerance nan", ["regress", "--problem", "koza-1", "--front-tolerance", "nan"], "user"),
        ("cli", "regress --front-tolerance -1", ["regress", "--problem", "koza-1", "--front-tolerance=-1"], "user"),
        ("cli", "regress --parsimony inf", ["regress", "--problem", "koza-1", "--parsimony", "inf"], "user"),
        ("cli", "regress --metric bogus", ["regress", "--problem", "koza-1", "--metric", "bogus"], "user"),
        ("cli", "regress --machine bogus", ["regress", "--problem", "koza-1", "--machine", "bogus"], "user"),
        ("cli", "regress --representation bogus", ["regress", "--problem", "koza-1", "--representation", "bogus"], "user"),
        ("cli", "regress --backend bogus", ["regress", "--problem", "koza-1", "--backend", "bogus"], "user"),
        ("cli", "regress --threads 0", ["regress", "--problem", "koza-1", "--threads", "0"], "user"),
        ("cli", "eval --backend bogus", ["eval", "m.json", "d.csv", "--backend", "bogus"], "user"),
        ("cli", "bench --bogus", ["bench", "--bogus"], "user"),
        ("cli", "list extra arg", ["list", "extra"], "user"),
        ("cli", "unknown subcommand", ["frobnicate"], "user"),
    ]
    a.many(items)


def g_csv(a):
    """CSV files for regress --data/--test and eval."""
    good = "x,y\n" + "".join(f"{i/10},{(i/10)**2}\n" for i in range(30))
    cases = {
        "ragged row": good + "1.0\n",
        "extra cell": good + "1.0,2.0,3.0\n",
        "nan cell": good + "nan,1\n",
        "inf cell": good + "inf,1\n",
        "1e400 cell": good + "1e400,1\n",
        "text cell": good + "abc,1\n",
        "empty cell": good + ",1\n",
        "empty file": "",
        "header only": "x,y\n",
        "one row": "x,y\n1,2\n",
        "duplicate target": "x,y,y\n" + "".join(f"{i},{i},{i}\n" for i in range(10)),
        "duplicate input": "x,x,y\n" + "".join(f"{i},{i},{i}\n" for i in range(10)),
        "missing target": "x,z\n" + "".join(f"{i},{i}\n" for i in range(10)),
        "target only": "y\n" + "".join(f"{i}\n" for i in range(10)),
        "non-utf8": b"x,y\n1,2\n\xff\xfe,3\n",
        "bom header": "\ufeffx,y\n" + "".join(f"{i},{i}\n" for i in range(10)),
        "crlf": good.replace("\n", "\r\n"),
        "empty header name": ",y\n" + "".join(f"{i},{i}\n" for i in range(10)),
        "constant target": "x,y\n" + "".join(f"{i},5\n" for i in range(10)),
        "blank lines": "x,y\n1,1\n\n2,4\n\n3,9\n",
        "quoted": 'x,y\n"1","1"\n"2","4"\n"3","9"\n',
        "a directory": None,
    }
    items = []
    for case, content in cases.items():
        if content is None:
            f = str(a.out / "files")
        else:
            f = a.file("csv-" + re.sub(r"\W+", "-", case) + ".csv", content)
        expect = "nopanic" if case in ("crlf", "bom header", "constant target", "blank lines", "quoted", "one row") else "user"
        out = a.fresh("csv-" + re.sub(r"\W+", "-", case))
        items.append(("csv", f"regress --data: {case}", ["regress", "--data", f, "--target", "y", "--generations", "2", "--out", out], expect))
        items.append(("csv", f"regress --linear --data: {case}", ["regress", "--data", f, "--target", "y", "--representation", "linear", "--generations", "2", "--out", out + "-l"], expect))
    goodf = a.file("csv-good.csv", good)
    items.append(("csv", "--test with other columns", ["regress", "--data", goodf, "--target", "y", "--test", a.file("csv-other.csv", "a,b\n1,2\n"), "--generations", "1", "--out", a.fresh("csv-t")], "user"))
    items.append(("csv", "--test empty", ["regress", "--data", goodf, "--target", "y", "--test", a.file("csv-empty2.csv", ""), "--generations", "1", "--out", a.fresh("csv-t2")], "user"))
    items.append(("csv", "--data missing", ["regress", "--data", "/nonexistent.csv", "--target", "y"], "user"))
    items.append(("csv", "--target missing flag", ["regress", "--data", goodf], "user"))
    a.many(items)


def g_eval(a):
    """Model files for eval."""
    good = "x,y\n" + "".join(f"{i/10},{(i/10)**2}\n" for i in range(30))
    goodf = a.file("eval-good.csv", good)
    tree = a.fresh("eval-tree")
    lin = a.fresh("eval-lin")
    a.attack("eval", "setup: tree model", ["regress", "--data", goodf, "--target", "y", "--generations", "2", "--out", tree], "ok", 60)
    a.attack("eval", "setup: linear model", ["regress", "--data", goodf, "--target", "y", "--representation", "linear", "--generations", "2", "--out", lin], "ok", 60)
    items = []
    for kind, d in (("tree", tree), ("linear", lin)):
        m = Path(d) / "model.json"
        if not m.exists():
            continue
        text = m.read_text()
        model = json.loads(text)
        cases = {
            "truncated": text[: len(text) // 2],
            "empty": "",
            "not json": "hello",
            "json array": "[1,2,3]",
            "non-utf8": b"\xff\xfe" + text.encode(),
            "a header.json": (Path(d) / "header.json").read_text(),
        }
        # Tampered fields: every top-level field removed, set to null, a string, a big number.
        for k in list(model):
            for label, v in (("null", None), ("string", "zzz"), ("huge", 1e308), ("neg", -1), ("empty list", [])):
                mm = dict(model)
                mm[k] = v
                cases[f"{k} = {label}"] = json.dumps(mm)
            mm = dict(model)
            del mm[k]
            cases[f"{k} removed"] = json.dumps(mm)
        for case, content in cases.items():
            f = a.file(f"model-{kind}-" + re.sub(r"\W+", "-", case) + ".json", content)
            for backend in ("interp", "jit"):
                items.append(("eval", f"{kind} model: {case} ({backend})", ["eval", f, goodf, "--backend", backend], "nopanic"))
        for case, content in {
            "missing input column": "y,z\n1,2\n",
            "nan input": "x,y\nnan,1\n",
            "text input": "x,y\nabc,1\n",
            "empty": "",
            "header only": "x,y\n",
            "ragged": "x,y\n1\n",
        }.items():
            f = a.file(f"evaldata-{kind}-" + re.sub(r"\W+", "-", case) + ".csv", content)
            exp = "nopanic" if case in ("nan input", "header only") else "user"
            items.append(("eval", f"{kind} model, data: {case}", ["eval", str(m), f], exp))
    items.append(("eval", "model missing", ["eval", "/nonexistent.json", goodf], "user"))
    items.append(("eval", "an experiment checkpoint as model", ["eval", str(a.out / "runs" / "folder-light" / "checkpoint.json"), goodf], "user"))
    a.many(items)


def run_small(a, name, out, extra=(), timeout=300):
    f = a.file("small-" + name, small(name))
    return f, a.exe(["run", f, "--out", out, "--json"] + list(extra), timeout)


def g_folder(a):
    """Damaged results folders given to resume, view, plot; --out at odd places."""
    base = a.fresh("folder-light")
    f, (rc, err, _, s) = run_small(a, "sbot-light.toml", base)
    a.record("folder", "setup: small sbot-light run", ["run", f, "--out", base], "ok", rc, err, s)
    kbase = a.fresh("folder-khepera")
    kf, (rc, err, _, s) = run_small(a, "khepera-direct.toml", kbase)
    a.record("folder", "setup: small khepera-direct run", ["run", kf, "--out", kbase], "ok", rc, err, s)
    # A fresh copy of `base` with one file damaged.
    def damaged(tag, fn, src=base):
        d = a.fresh("dmg-" + tag)
        shutil.copytree(src, d)
        fn(Path(d))
        return d

    ck = (Path(base) / "checkpoint.json").read_text()
    hd = (Path(base) / "header.json").read_text()
    kck = (Path(kbase) / "checkpoint.json").read_text()
    cj = json.loads(ck)
    hj = json.loads(hd)

    def put(name, content):
        return lambda d: (d / name).write_bytes(content if isinstance(content, bytes) else content.encode())

    def rm(name):
        return lambda d: (d / name).unlink()

    def tamper_ck(fn):
        c = json.loads(ck)
        fn(c)
        return put("checkpoint.json", json.dumps(c))

    def tamper_hd(fn):
        h = json.loads(hd)
        fn(h)
        return put("header.json", json.dumps(h))

    def setk(obj, path, v):
        for p in path[:-1]:
            obj = obj[p]
        obj[path[-1]] = v

    def saved(d):
        """The saved individuals and tracks (anything but the lifecycle's own files)."""
        own = {"header.json", "checkpoint.json", "summary.json"}
        return [p for p in list(d.glob("*.json")) + list(d.glob("models/*.json")) if p.name not in own]

    cases = {
        "checkpoint truncated": put("checkpoint.json", ck[: len(ck) // 2]),
        "checkpoint empty": put("checkpoint.json", ""),
        "checkpoint non-utf8": put("checkpoint.json", b"\xff" + ck.encode()),
        "checkpoint missing": rm("checkpoint.json"),
        "checkpoint of another family": put("checkpoint.json", kck),
        "checkpoint format other": tamper_ck(lambda c: c.update(format="something-else")),
        "checkpoint state null": tamper_ck(lambda c: c.update(state=None)),
        "checkpoint state {}": tamper_ck(lambda c: c.update(state={})),
        "checkpoint log_bytes huge": tamper_ck(lambda c: c.update(log_bytes=10**15)),
        "checkpoint log_bytes -1": tamper_ck(lambda c: c.update(log_bytes=-1)),
        "checkpoint progress nan-ish": tamper_ck(lambda c: c.update(progress=1e308)),
        "checkpoint next_checkpoint 0": tamper_ck(lambda c: c.update(next_checkpoint=0.0, finished=False, progress=0.0)),
        "header truncated": put("header.json", hd[: len(hd) // 2]),
        "header missing": rm("header.json"),
        "header config of another family": put("header.json", (Path(kbase) / "header.json").read_text()),
        "header version 0.0.0": tamper_hd(lambda h: h.update(version="0.0.0")),
        "header format other": tamper_hd(lambda h: h.update(format="other")),
        "header config unknown field": tamper_hd(lambda h: h["config"].update(bogus=1)),
        "header config population 0": tamper_hd(lambda h: h["config"].update(population_size=0)),
        "header config seed string": tamper_hd(lambda h: h["config"].update(seed="x")),
        "log missing": rm("log.ndjson"),
        "log truncated": put("log.ndjson", (Path(base) / "log.ndjson").read_text()[:50]),
        "log garbage": put("log.ndjson", "garbage\n{{{\n"),
        "models missing": lambda d: [shutil.rmtree(d / "models", ignore_errors=True)] + [p.unlink() for p in saved(d)],
        "model files corrupt": lambda d: [p.write_text("{") for p in saved(d)],
        "model files empty": lambda d: [p.write_text("") for p in saved(d)],
        "summary missing": rm("summary.json"),
    }
    # Tampered state fields: each top-level state key nulled.
    if isinstance(cj.get("state"), dict):
        for k in cj["state"]:
            cases[f"checkpoint state.{k} = null"] = tamper_ck(lambda c, k=k: c["state"].update({k: None}))
            cases[f"checkpoint state.{k} = 'x'"] = tamper_ck(lambda c, k=k: c["state"].update({k: "x"}))
    items = []
    for tag, fn in cases.items():
        d = damaged(re.sub(r"\W+", "-", tag), fn)
        # resume on a copy so that view/plot see the damage too.
        d2 = a.fresh("dmg2-" + re.sub(r"\W+", "-", tag))
        shutil.copytree(d, d2)
        items.append(("folder", f"resume: {tag}", ["resume", d2, "--json"], "nopanic", 120))
        items.append(("folder", f"view: {tag}", ["view", d], "nopanic", 120))
        items.append(("folder", f"view -g 2: {tag}", ["view", d, "-g", "2"], "nopanic", 120))
        items.append(("folder", f"plot: {tag}", ["plot", d], "nopanic", 120))
    items += [
        ("folder", "resume: no such folder", ["resume", "/nonexistent-dir"], "user"),
        ("folder", "resume: a file", ["resume", f], "user"),
        ("folder", "resume: empty folder", ["resume", a.fresh("emptyd") and _mk(a.fresh("emptyd"))], "user"),
        ("folder", "view: no such folder", ["view", "/nonexistent-dir"], "user"),
        ("folder", "plot: no such folder", ["plot", "/nonexistent-dir"], "user"),
        ("folder", "view --at 1e9", ["view", base, "--at", "1e9"], "nopanic"),
        ("folder", "khepera view --at 1e9", ["view", kbase, "--at", "1e9"], "nopanic"),
        ("folder", "khepera view --at 0", ["view", kbase, "--at", "0"], "nopanic"),
        ("folder", "view finished run", ["view", base], "ok"),
        ("folder", "resume finished run", ["resume", a.fresh("resume-finished") and _cp(base, a.fresh("resume-finished"))], "ok"),
        ("folder", "run --out a file", ["run", f, "--out", f], "user"),
        ("folder", "run --out under a file", ["run", f, "--out", f + "/sub"], "user"),
        ("folder", "run --out /proc (cannot create)", ["run", f, "--out", "/proc/evojit-audit"], "user"),
        ("folder", "batch --out a file", ["batch", f, "--seeds", "1", "--out", f], "user"),
        ("folder", "regress --out a file", ["regress", "--problem", "koza-1", "--generations", "1", "--out", f], "user"),
    ]
    a.many(items)
    # Read-only folder, as an unprivileged user (root ignores permissions).
    ro = a.fresh("readonly")
    os.makedirs(ro)
    os.chmod(ro, 0o555)
    os.chmod(a.out, 0o755)
    os.chmod(a.out / "files", 0o755)
    os.chmod(f, 0o644)
    a.attack("folder", "run --out read-only folder (uid 65534)", ["run", f, "--out", ro + "/sub"], "user", user=True)
    a.attack("folder", "regress --out read-only folder (uid 65534)", ["regress", "--problem", "koza-1", "--generations", "1", "--out", ro + "/sub"], "user", user=True)
    rocopy = a.fresh("ro-run")
    shutil.copytree(base, rocopy)
    subprocess.run(["chmod", "-R", "a-w", rocopy])
    a.attack("folder", "resume read-only run (uid 65534)", ["resume", rocopy], "user", user=True)
    a.attack("folder", "plot read-only run (uid 65534)", ["plot", rocopy], "user", user=True)
    # An existing, different run at --out: nothing lost.
    victim = a.fresh("victim")
    shutil.copytree(kbase, victim)
    before = (Path(victim) / "log.ndjson").read_bytes()
    rc, err, _, s = a.exe(["run", f, "--out", victim, "--json"], 120)
    after = (Path(victim) / "log.ndjson").read_bytes() if (Path(victim) / "log.ndjson").exists() else b""
    a.record("folder", "run --out an existing run of another file", ["run", f, "--out", victim], "user", rc, err, s,
             note="log kept" if after == before else "log overwritten")
    # An unfinished run at --out.
    unf = a.fresh("unfinished")
    rc, err, _, s = a.exe(["run", f, "--out", unf, "--interrupt-at", "1"], 120)
    before = (Path(unf) / "log.ndjson").read_bytes()
    rc, err, _, s = a.exe(["run", f, "--out", unf, "--json"], 120)
    after = (Path(unf) / "checkpoint.json").read_text() if (Path(unf) / "checkpoint.json").exists() else ""
    a.record("folder", "run --out an unfinished run of the same file", ["run", f, "--out", unf], "user", rc, err, s)
    # The same file run twice into one folder: a rerun reproduces it, allowed.
    a.attack("folder", "run --out a finished run of the same file", ["run", f, "--out", base, "--json"], "ok", 120)
    nonrun = a.fresh("nonrun")
    os.makedirs(nonrun)
    Path(nonrun, "notes.txt").write_text("mine")
    a.attack("folder", "run --out a non-empty folder that is no run", ["run", f, "--out", nonrun], "user", 120)


def _mk(d):
    os.makedirs(d, exist_ok=True)
    return d


def _cp(src, d):
    shutil.copytree(src, d)
    return d


def g_threads(a):
    """--threads 1 vs 2: byte-identical logs, one short run per family."""
    names = ["khepera-direct.toml", "khepera-memory.toml", "boxpush-gp.toml", "aibo-gprl.toml", "hoap-gprl.toml", "subsumption.toml", "subsumption-direct.toml", "sbot-light.toml", "sbot-incremental.toml", "sbot-directed-minimal.toml"]
    for name in names:
        logs = []
        for t in ("1", "2"):
            out = a.fresh(f"threads-{name}-{t}")
            f, (rc, err, _, s) = run_small(a, name, out, ["--threads", t])
            logs.append((Path(out) / "log.ndjson").read_bytes() if rc == 0 else None)
        note = "same" if logs[0] is not None and logs[0] == logs[1] else ("failed" if None in logs else "differ")
        a.record("threads", f"{name}: --threads 1 vs 2", ["run", f, "--threads", "1|2"], "same", rc, err, s, note)
    for extra in (["--representation", "tree"], ["--representation", "linear"]):
        logs = []
        for t in ("1", "2"):
            out = a.fresh(f"threads-regress-{extra[1]}-{t}")
            rc, err, _, s = a.exe(["regress", "--problem", "koza-1", "--generations", "3", "--seed", "2", "--threads", t, "--out", out] + extra, 120)
            # Regress logs carry wall seconds; compare without them.
            try:
                recs = [json.loads(l) for l in (Path(out) / "log.ndjson").read_text().splitlines()]
                for r in recs:
                    r.pop("seconds", None)
                logs.append(recs)
            except Exception:  # noqa: BLE001
                logs.append(None)
        note = "same" if logs[0] is not None and logs[0] == logs[1] else "differ"
        a.record("threads", f"regress koza-1 {extra[1]}: --threads 1 vs 2 (log minus seconds)", ["regress", "--threads", "1|2"], "same", rc, err, s, note)


# Larger runs for the kill loop (about a second each), checkpointed often.
KILL = {
    "sbot-light.toml": {"num_generations": "30"},
    "khepera-memory.toml": {"duration_min": "3.0"},
    "khepera-direct.toml": {"duration_min": "6.0"},
    "boxpush-gp.toml": {"generations": "12", "population": "200"},
    "subsumption.toml": {"generations": "10", "population": "200", "checkpoint_every": "1"},
    "aibo-gprl.toml": {"generations": "4"},
}


def g_kill(a, rounds=None, families=None):
    """kill -9 at random times, resume until finished, compare with an uninterrupted run."""
    families = families or ["sbot-light.toml", "khepera-memory.toml", "boxpush-gp.toml", "subsumption.toml", "aibo-gprl.toml", "khepera-direct.toml"]
    rng = random.Random(7)
    for name in families:
        straight = a.fresh(f"kill-{name}-straight")
        f = a.file("kill-" + name, with_(small(name), KILL.get(name, {})))
        rc, err, _, secs = a.exe(["run", f, "--out", straight, "--json"], 300)
        if rc != 0:
            a.record("kill", f"{name}: straight run", ["run", f], "ok", rc, err, secs)
            continue
        want = (Path(straight) / "log.ndjson").read_bytes()
        for trial in range(rounds or 5):
            d = a.fresh(f"kill-{name}-{trial}")
            kills, resumes, notes = 0, 0, []
            cmd = [a.bin, "run", f, "--out", d, "--json"]
            final = None
            for attempt in range(30):
                p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
                delay = rng.uniform(0.02, max(0.1, secs * 0.6))
                try:
                    p.wait(timeout=delay)
                except subprocess.TimeoutExpired:
                    p.send_signal(signal.SIGKILL)
                    p.wait()
                    kills += 1
                err = p.stderr.read().decode(errors="replace")
                if p.returncode == 0:
                    final = 0
                    break
                if "start it with `evojit run" in err:
                    # Killed before the header was written: what the message says to do.
                    cmd = [a.bin, "run", f, "--out", d, "--json"]
                    notes.append("restarted (killed before its header)")
                    continue
                if p.returncode not in (-9, 0):
                    notes.append(f"rc {p.returncode}: {err.strip()[:200]}")
                    final = p.returncode
                    break
                cmd = [a.bin, "resume", d, "--json"]
                resumes += 1
            got = (Path(d) / "log.ndjson").read_bytes() if (Path(d) / "log.ndjson").exists() else b""
            same = final == 0 and got == want
            note = ("same" if same else "differ") + f" ({kills} kills, {resumes} resumes)"
            if notes:
                note += "; " + "; ".join(notes)
                notes = [n for n in notes if not n.startswith("restarted")]
            a.record("kill", f"{name}: kill -9 loop #{trial}", ["run|resume", f], "same", final if final is not None else -1, "\n".join(notes), secs, note if not same else "same")
            a.rows[-1]["note"] = note


def leaves(value, path=(), depth=0):
    """(path, leaf) pairs of a JSON value, arrays cut to their first two elements."""
    if depth > 6:
        return
    if isinstance(value, dict):
        for k, v in value.items():
            yield from leaves(v, path + (k,), depth + 1)
    elif isinstance(value, list):
        if not value:
            yield path, value
        for i, v in enumerate(value[:2]):
            yield from leaves(v, path + (i,), depth + 1)
    else:
        yield path, value


def set_path(value, path, new):
    obj = value
    for p in path[:-1]:
        obj = obj[p]
    obj[path[-1]] = new


# One small file per family (both subsumption methods, two s-bot kinds).
FAMILIES = ["khepera-direct.toml", "khepera-memory.toml", "boxpush-gp.toml", "aibo-gprl.toml", "hoap-gprl.toml", "subsumption.toml", "subsumption-direct.toml", "sbot-light.toml", "sbot-incremental.toml"]


def interrupted(a, name, tag):
    """A small run of `name` stopped by --interrupt-at early on: (file, folder, at, exe result)."""
    d = a.fresh(f"{tag}-{name}")
    f = a.file(f"{tag}-{name}", small(name))
    at = "0.3" if name == "khepera-memory.toml" else "1"
    return f, d, at, a.exe(["run", f, "--out", d, "--interrupt-at", at], 120)


BAD_LEAVES = (("null", None), ("-1", -1), ("huge", 1e300), ("text", "x"), ("2^40", 2**40))


def damaged(value, shapes=None, labels=BAD_LEAVES):
    """(path, label, copy of `value` with that leaf replaced): one path per distinct shape
    (array indices folded), at most `shapes` of them, each with every bad leaf of `labels`."""
    seen = set()
    for path, _ in leaves(value):
        shape = tuple("#" if isinstance(p, int) else p for p in path)
        if shape in seen or (shapes is not None and len(seen) >= shapes):
            continue
        seen.add(shape)
        for label, bad in labels:
            copy = json.loads(json.dumps(value))
            set_path(copy, path, bad)
            yield path, label, copy


def tag_of(path, label):
    return re.sub(r"\W+", "-", ".".join(map(str, path)))[:60] + "-" + re.sub(r"\W+", "-", label)


def g_state(a):
    """Every leaf of a checkpoint's state (depth <= 6, arrays' first 2) damaged, every family; resume."""
    names = FAMILIES
    items = []
    for name in names:
        f, base, at, (rc, err, _, secs) = interrupted(a, name, "state")
        if rc != 130:
            a.record("state", f"{name}: setup (interrupt at 1)", ["run", f], "ok", rc, err, secs)
            continue
        ck = json.loads((Path(base) / "checkpoint.json").read_text())
        for path, label, state in damaged(ck["state"]):
            c = dict(ck, state=state)
            d = a.fresh(f"st-{name}-{tag_of(path, label)}")
            shutil.copytree(base, d)
            (Path(d) / "checkpoint.json").write_text(json.dumps(c))
            items.append(("state", f"{name}: state.{'.'.join(map(str, path))} = {label}", ["resume", d, "--json"], "nopanic", 60))
    a.many(items)


def g_model(a):
    """Every leaf of a saved model (tree and linear regress models, experiment models) damaged; eval or view."""
    good = "x,y\n" + "".join(f"{i/10},{(i/10)**2}\n" for i in range(30))
    goodf = a.file("model-good.csv", good)
    items = []
    for kind, extra in (("tree", []), ("linear", ["--representation", "linear"]), ("i32", ["--representation", "linear", "--machine", "i32"])):
        d = a.fresh(f"model-{kind}")
        data = goodf if kind != "i32" else a.file("model-int.csv", "x,y\n" + "".join(f"{i},{i*i+1}\n" for i in range(20)))
        rc, err, _, secs = a.exe(["regress", "--data", data, "--target", "y", "--generations", "2", "--out", d] + extra, 60)
        if rc != 0:
            a.record("model", f"{kind}: setup", ["regress"], "ok", rc, err, secs)
            continue
        model = json.loads((Path(d) / "model.json").read_text())
        for path, label, m in damaged(model):
            f = a.file(f"model-{kind}-{tag_of(path, label)}.json", json.dumps(m))
            for backend in ("interp", "jit"):
                items.append(("model", f"{kind} model.{'.'.join(map(str, path))} = {label} ({backend})", ["eval", f, data, "--backend", backend], "nopanic", 30))
    # Experiment models read by `view`: the Khepera model.json, the s-bot best and the box-pushing model.
    for name in ["khepera-direct.toml", "khepera-memory.toml", "boxpush-gp.toml", "subsumption.toml", "sbot-light.toml"]:
        base = a.fresh(f"vmodel-{name}")
        f = a.file("vmodel-" + name, small(name))
        rc, err, _, secs = a.exe(["run", f, "--out", base, "--json"], 120)
        if rc != 0:
            a.record("model", f"{name}: setup", ["run", f], "ok", rc, err, secs)
            continue
        own = {"header.json", "checkpoint.json", "summary.json", "batch.json"}
        for mf in sorted(Path(base).glob("*.json")):
            if mf.name in own:
                continue
            try:
                model = json.loads(mf.read_text())
            except Exception:  # noqa: BLE001
                continue
            for path, label, m in damaged(model, shapes=60, labels=BAD_LEAVES[:4]):
                d = a.fresh(f"vm-{name}-{tag_of(path, mf.name + '.' + label)}")
                shutil.copytree(base, d)
                (Path(d) / mf.name).write_text(json.dumps(m))
                items.append(("model", f"{name}: view, {mf.name}.{'.'.join(map(str, path))} = {label}", ["view", d], "nopanic", 60))
    a.many(items)


def g_partial(a):
    """view / plot / batch on interrupted and killed runs of every family; SIGINT at random times; bench flags."""
    names = FAMILIES
    items = []
    for name in names:
        f, d, at, (rc, err, _, secs) = interrupted(a, name, "partial")
        a.record("partial", f"{name}: run --interrupt-at {at}", ["run", f], "nopanic", rc, err, secs)
        for cmd in (["view", d], ["view", d, "--at", "1"], ["plot", d]):
            items.append(("partial", f"{name}: {cmd[0]} {' '.join(cmd[2:])} on an interrupted run", cmd, "nopanic", 60))
        # Only a header (killed at once).
        d2 = a.fresh(f"partial0-{name}")
        os.makedirs(d2)
        shutil.copy(Path(d) / "header.json", d2)
        for cmd in (["view", d2], ["plot", d2]):
            items.append(("partial", f"{name}: {cmd[0]} on a run killed before any record", cmd, "nopanic", 60))
    a.many(items)
    # Ctrl-C (SIGINT) at random times: exit 130, then resume gives the uninterrupted log.
    rng = random.Random(11)
    for name in ["sbot-light.toml", "boxpush-gp.toml", "subsumption.toml", "khepera-memory.toml"]:
        f = a.file("sigint-" + name, with_(small(name), KILL.get(name, {})))
        straight = a.fresh(f"sigint-{name}-straight")
        rc, err, _, secs = a.exe(["run", f, "--out", straight, "--json"], 300)
        want = (Path(straight) / "log.ndjson").read_bytes()
        for trial in range(3):
            d = a.fresh(f"sigint-{name}-{trial}")
            p = subprocess.Popen([a.bin, "run", f, "--out", d, "--json"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            time.sleep(rng.uniform(0.05, max(0.1, secs * 0.6)))
            p.send_signal(signal.SIGINT)
            p.wait()
            err = p.stderr.read().decode(errors="replace")
            code = p.returncode
            r2 = a.exe(["resume", d, "--json"], 300) if code == 130 else (code, err, b"", 0)
            got = (Path(d) / "log.ndjson").read_bytes() if (Path(d) / "log.ndjson").exists() else b""
            note = "same" if r2[0] == 0 and got == want else f"differ (run exit {code}, resume exit {r2[0]})"
            a.record("sigint", f"{name}: SIGINT #{trial} (run exit {code}), resume", ["run|resume", f], "same", r2[0], r2[1], secs, note)
    # Two processes into one folder at once: one runs, the other is refused; the log is whole.
    for name in ["sbot-light.toml", "boxpush-gp.toml"]:
        f = a.file("twice-" + name, with_(small(name), KILL.get(name, {})))
        straight = a.fresh(f"twice-{name}-straight")
        a.exe(["run", f, "--out", straight, "--json"], 300)
        d = a.fresh(f"twice-{name}")
        procs = [subprocess.Popen([a.bin, "run", f, "--out", d, "--json"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for _ in range(2)]
        codes = sorted(p.wait() for p in procs)
        errs = " / ".join(p.stderr.read().decode(errors="replace").strip()[:160] for p in procs)
        same = (Path(d) / "log.ndjson").read_bytes() == (Path(straight) / "log.ndjson").read_bytes()
        # Either the second was refused (0, 2) or it started after the first had finished (0, 0).
        good = same and codes in ([0, 2], [0, 0])
        a.record("partial", f"{name}: two runs into one --out at once", ["run", f, "x2"], "same", codes[-1], errs, 0, "same" if good else f"codes {codes}, log {'same' if same else 'differs'}")
    items = [
        ("bench", "bench --machines bogus", ["bench", "--machines", "bogus"], "user"),
        ("bench", "bench --machines ''", ["bench", "--machines", ""], "user"),
        ("bench", "bench --threads 0", ["bench", "--threads", "0"], "user"),
        ("bench", "bench --threads 99999", ["bench", "--threads", "99999"], "user"),
    ]
    a.many(items)
    # The default job with an unwritable current folder (uid 65534).
    ro = a.fresh("demo-ro")
    os.makedirs(ro)
    os.chmod(ro, 0o555)
    a.attack("bench", "default job in a read-only folder (uid 65534)", [], "user", 120, user=True, cwd=ro)


GROUPS = {
    "toml": g_toml,
    "cli": g_cli,
    "csv": g_csv,
    "folder": g_folder,
    "eval": g_eval,
    "threads": g_threads,
    "kill": g_kill,
    "fields": g_fields,
    "state": g_state,
    "model": g_model,
    "partial": g_partial,
}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "evojit"))
    ap.add_argument("--out", default="/tmp/evojit-audit")
    ap.add_argument("--only", default=",".join(GROUPS))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--files", default="", help="fields: these experiment files (default: one per family)")
    args = ap.parse_args()
    if args.list:
        for k, g in GROUPS.items():
            print(f"{k:8} {g.__doc__}")
        return
    a = Audit(args.bin, args.out, args.jobs)
    (a.out / "files").mkdir(parents=True, exist_ok=True)
    for g in args.only.split(","):
        if g == "fields" and args.files:
            g_fields(a, files=args.files.split(","))
        else:
            GROUPS[g](a)
    (a.out / "results.json").write_text(json.dumps(a.rows, indent=1))
    print("| group | attack | expect | exit | panic | message / note | pass |")
    print("|---|---|---|---|---|---|---|")
    for r in a.rows:
        msg = (r["message"] + (" — " + r["note"] if r["note"] else "")).replace("|", "\\|")
        print(f"| {r['group']} | {r['attack']} | {r['expect']} | {r['rc']} | {'PANIC' if r['panic'] else ''} | {msg} | {'ok' if r['pass'] else '**FAIL**'} |")
    fails = [r for r in a.rows if not r["pass"]]
    print(f"\n{len(a.rows)} attacks, {len(fails)} failed", file=sys.stderr)
    sys.exit(1 if fails else 0)


if __name__ == "__main__":
    main()
