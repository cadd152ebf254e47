#!/usr/bin/env python3
"""Issue-16 speed figures: `verify --manifest` against `verify --deep`, and `diff`
of a release and a copy of it (one licence changed, so every head is compared)
against a header-only `verify` of both, on a paper-scale synthetic release (seed 1),
interleaved runs, median of N.

    cargo build --release
    python3 benches/versions.py [--runs 5] [--work /tmp/bhp-versions]

Prints a Markdown table. Every figure is from this one run on this machine.
"""
import argparse
import os
import shutil
import statistics
import subprocess
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "bengal-hp")


def wall(cmd, ok=(0, 1)):
    t = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    dt = time.perf_counter() - t
    if p.returncode not in ok:
        raise SystemExit(f"{' '.join(cmd)} exited {p.returncode}:\n{p.stderr.decode()}")
    return dt


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--work", default="/tmp/bhp-versions")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    rel = {}
    rel[1] = os.path.join(a.work, "paper1")
    if not os.path.isdir(rel[1]):
        subprocess.run([BIN, "synth", "--out", rel[1], "--scale", "paper", "--seed", "1", "--quiet"], check=True)
    # B: a copy of A with one licence changed, so that diff compares every head in both.
    rel[2] = os.path.join(a.work, "paper1-copy")
    if not os.path.isdir(rel[2]):
        shutil.copytree(rel[1], rel[2])
        csv_path = os.path.join(rel[2], "Bengal-HP_RU", "test.csv")
        with open(csv_path, encoding="utf-8") as f:
            text = f.read()
        with open(csv_path, "w", encoding="utf-8") as f:
            f.write(text.replace("CC BY-SA 4.0", "CC BY 4.0", 1))
    manifest = os.path.join(a.work, "manifest.json")
    if not os.path.exists(manifest):
        subprocess.run([BIN, "manifest", rel[1], "-o", manifest, "-q"], check=True)
    cases = {
        "verify --deep": [[BIN, "verify", rel[1], "--deep", "-q"]],
        "verify --deep --manifest": [[BIN, "verify", rel[1], "--deep", "--manifest", manifest, "-q"]],
        "verify --manifest": [[BIN, "verify", rel[1], "--manifest", manifest, "-q"]],
        "manifest": [[BIN, "manifest", rel[1]]],
        "verify A + verify B (headers)": [[BIN, "verify", rel[1], "-q"], [BIN, "verify", rel[2], "-q"]],
        "diff A B": [[BIN, "diff", rel[1], rel[2], "-q"]],
    }
    for cmds in cases.values():  # warm the page cache
        for c in cmds:
            wall(c)
    times = {k: [] for k in cases}
    for _ in range(a.runs):
        for k, cmds in cases.items():
            times[k].append(sum(wall(c) for c in cmds))
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"| case | median s ({a.runs} runs) | min–max |")
    print("| --- | --- | --- |")
    for k, v in times.items():
        print(f"| {k} | {med[k]:.2f} | {min(v):.2f}–{max(v):.2f} |")
    print()
    print(f"verify --deep --manifest / verify --deep = {med['verify --deep --manifest'] / med['verify --deep']:.2f}x (target <= 1.3)")
    print(f"diff A B / (verify A + verify B) = {med['diff A B'] / med['verify A + verify B (headers)']:.2f}x (target <= 2)")


if __name__ == "__main__":
    main()
