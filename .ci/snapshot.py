#!/usr/bin/env python3
"""What every command prints and writes on the mini fixture, as one JSON file, to compare
two builds: a refactoring that changes no behaviour leaves it byte-identical.

    python3 .ci/snapshot.py BIN OUT.json           # run BIN's commands, record them
    python3 .ci/snapshot.py --compare A.json B.json  # differences; exit 1 if any

Each command runs in a fresh temporary folder (its working directory, holding its
outputs); recorded are its exit code, its standard output and error (with the temporary
folder and this repository's path replaced by {tmp} and {root}), and the SHA-256 of
every file it wrote. Progress bars are off (NO_COLOR, no terminal); timing lines
("in 0.12 s") are the only text normalised beyond the paths.
"""

import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MINI = os.path.join(ROOT, "fixtures", "mini")
PROFILE = os.path.join(MINI, "expected.json")
PREDS = os.path.join(ROOT, "fixtures", "eval", "mini_model.csv")
FIX = "image,split,yaw,pitch,roll,status,annotator,utc,note\n" \
      "DSC_4190_1.jpg,train,10,10,10,corrected,A,2026-12-22T00:00:00Z,\n" \
      "Boy_at_Rajshahi_(2010)_0.jpg,train,,,,excluded,A,2026-12-22T00:00:00Z,blurred\n"

# (name, arguments); {m} the mini release, {out} the run's folder.
RUNS = [
    ("inspect", ["inspect", "{m}"]),
    ("inspect-json", ["inspect", "{m}", "--format", "json"]),
    ("verify", ["verify", "{m}", "--expect", PROFILE]),
    ("verify-json", ["verify", "{m}", "--format", "json"]),
    ("verify-deep-md", ["verify", "{m}", "--deep", "--format", "markdown"]),
    ("stats", ["stats", "{m}"]),
    ("stats-json", ["stats", "{m}", "--format", "json"]),
    ("stats-csv", ["stats", "{m}", "--format", "csv", "--table", "distributions"]),
    ("stats-tables", ["stats", "{m}", "--table", "all", "-o", "{out}/tables"]),
    ("stats-plots", ["stats", "{m}", "--plot", "{out}/plots"]),
    ("rederive", ["rederive", "{m}"]),
    ("rederive-json", ["rederive", "{m}", "--format", "json", "--out", "{out}/rows.csv"]),
    ("eval", ["eval", "{m}", PREDS]),
    ("eval-json", ["eval", "{m}", PREDS, "--format", "json", "--bootstrap", "50", "--seed", "3"]),
    ("show", ["show", "{m}", "DSC_4190_1", "--out", "{out}/a.png"]),
    ("show-grid", ["show", "{m}", "--grid", "4", "--seed", "1", "--out", "{out}/g.png"]),
    ("export-table", ["export", "{m}", "--to", "table", "--out", "{out}/t"]),
    ("export-fsanet", ["export", "{m}", "--to", "fsanet-npz", "--out", "{out}/f"]),
    ("export-imagefolder", ["export", "{m}", "--to", "imagefolder", "--out", "{out}/i"]),
    ("export-300w", ["export", "{m}", "--to", "300w-lp", "--out", "{out}/w"]),
    ("manifest", ["manifest", "{m}", "-o", "{out}/m.json"]),
    ("diff", ["diff", "{m}", "{m}"]),
    ("apply", ["apply", "{m}", "{out}/fix.csv", "--out", "{out}/new", "--expect-out", "{out}/new.json"]),
    ("review-report", ["review", "{m}", "--corrections", "{out}/fix.csv", "--report"]),
    ("synth", ["synth", "--out", "{out}/s", "--scale", "mini", "--seed", "7"]),
    ("bad-path", ["verify", "{out}/nowhere"]),
]

TIMING = re.compile(r"\b\d+(\.\d+)? ?(ms|s)\b")


def digest(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def run(binary, name, args):
    with tempfile.TemporaryDirectory() as tmp:
        tmp = os.path.realpath(tmp)
        with open(os.path.join(tmp, "fix.csv"), "w") as f:
            f.write(FIX)
        argv = [a.replace("{m}", MINI).replace("{out}", tmp) for a in args]
        env = dict(os.environ, NO_COLOR="1", RAYON_NUM_THREADS="2")
        p = subprocess.run([binary, *argv], cwd=tmp, capture_output=True, env=env, timeout=600)

        def norm(b):
            t = b.decode("utf-8", "replace").replace(tmp, "{tmp}").replace(ROOT, "{root}")
            return TIMING.sub("{time}", t)

        files = {}
        for d, _, names in os.walk(tmp):
            for n in names:
                full = os.path.join(d, n)
                rel = os.path.relpath(full, tmp)
                if rel != "fix.csv":
                    files[rel] = digest(full)
        return {"args": args, "code": p.returncode, "stdout": norm(p.stdout),
                "stderr": norm(p.stderr), "files": dict(sorted(files.items()))}


def compare(a, b):
    differ = 0
    for name in sorted(set(a) | set(b)):
        x, y = a.get(name), b.get(name)
        if x == y:
            continue
        differ += 1
        print(f"== {name}")
        if x is None or y is None:
            print("   only in one snapshot")
            continue
        for key in ("code", "stdout", "stderr", "files"):
            if x[key] != y[key]:
                if key == "files":
                    for f in sorted(set(x[key]) | set(y[key])):
                        if x[key].get(f) != y[key].get(f):
                            print(f"   file {f}: {x[key].get(f, '-')[:12]} -> {y[key].get(f, '-')[:12]}")
                elif key == "code":
                    print(f"   exit {x[key]} -> {y[key]}")
                else:
                    xl, yl = x[key].splitlines(), y[key].splitlines()
                    for i in range(max(len(xl), len(yl))):
                        u = xl[i] if i < len(xl) else "<none>"
                        v = yl[i] if i < len(yl) else "<none>"
                        if u != v:
                            print(f"   {key} line {i + 1}:\n     - {u[:300]}\n     + {v[:300]}")
    print(f"{differ} of {len(set(a) | set(b))} runs differ")
    return differ


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--compare":
        with open(sys.argv[2]) as f:
            a = json.load(f)
        with open(sys.argv[3]) as f:
            b = json.load(f)
        sys.exit(1 if compare(a, b) else 0)
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    binary, out = os.path.abspath(sys.argv[1]), sys.argv[2]
    snap = {name: run(binary, name, args) for name, args in RUNS}
    with open(out, "w") as f:
        json.dump(snap, f, indent=1, sort_keys=True)
    print(f"wrote {out}: {len(snap)} runs")


if __name__ == "__main__":
    main()
