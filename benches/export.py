#!/usr/bin/env python3
"""Issue-18/25 speed figures: each `bengal-hp export` format against its baseline, on a
paper-scale synthetic release (seed 1) as a folder and as a stored zip, in the SAME
run, the cases alternating round by round, N rounds.

    cargo build --release
    cargo bench --bench decode_floor --no-run      # the fsanet-npz baseline
    python3 benches/export.py [--runs 5] [--work /tmp/bhp-export] [--only imagefolder,...]
                            [--baseline OTHER/bengal-hp]

Baselines: `cp -r` of the two image folders (for `imagefolder` and `300w-lp`), and
the decode floor (read and decode every JPEG once to RGB, zune-jpeg strict, all
cores: `benches/decode_floor.rs --rgb`, its own timer) for `fsanet-npz`. Every
output folder is removed before its run, outside the timing. Wall-clock seconds and
CPU seconds (user + sys of the child) are both printed: on a shared machine the
CPU figure moves less with the load. Prints the load average before and after.
`--baseline BIN` adds every export case run by another build (e.g. main's release
binary), in the same rounds, so that a change is compared on one machine state.
"""
import argparse
import glob
import os
import re
import shutil
import statistics
import subprocess
import time
import zipfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "bengal-hp")


def floor_bin():
    found = sorted(glob.glob(os.path.join(ROOT, "target", "release", "deps", "decode_floor-*")),
                   key=os.path.getmtime)
    found = [f for f in found if os.access(f, os.X_OK) and not f.endswith(".d")]
    if not found:
        raise SystemExit("no decode_floor binary: run `cargo bench --bench decode_floor --no-run`")
    return found[-1]


def run(cmd, clean=None):
    """(wall s, cpu s, stdout) of one command; `clean` is removed first, untimed."""
    if clean and os.path.exists(clean):
        shutil.rmtree(clean)
    before = os.times()
    t = time.perf_counter()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    dt = time.perf_counter() - t
    after = os.times()
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} exited {p.returncode}:\n{p.stderr.decode()}")
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return dt, cpu, p.stdout.decode()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--work", default="/tmp/bhp-export")
    ap.add_argument("--scale", default="paper", help="synth --scale of the release (paper: 12,894 heads)")
    ap.add_argument("--only", default="", help="comma-separated case names to keep (and their baselines)")
    ap.add_argument("--baseline", default="", help="another bengal-hp binary whose export cases run beside ours")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    rel = os.path.join(a.work, f"{a.scale}1")
    if not os.path.isdir(rel):
        subprocess.run([BIN, "synth", "--out", rel, "--scale", a.scale, "--seed", "1", "--quiet"], check=True)
    root = os.path.join(rel, "Bengal-HP_RU")
    zpath = os.path.join(a.work, f"{a.scale}1-stored.zip")
    if not os.path.exists(zpath):
        with zipfile.ZipFile(zpath, "w", zipfile.ZIP_STORED) as z:
            for d, _, files in sorted(os.walk(rel)):
                for f in sorted(files):
                    p = os.path.join(d, f)
                    z.write(p, os.path.relpath(p, rel))
    out = os.path.join(a.work, "out")
    # The decode floor is needed only for the fsanet-npz cases.
    need_floor = not a.only or "fsanet-npz" in a.only.split(",")
    floor = floor_bin() if need_floor else None

    def exp(src, to, binary=BIN):
        return [binary, "export", src, "--to", to, "--out", out, "-q"]

    cases = {
        "cp -r images": (["cp", "-r", os.path.join(root, "train", "images_train"),
                          os.path.join(root, "test", "images_test"), out], True),
        "imagefolder (folder)": (exp(rel, "imagefolder"), False),
        "imagefolder (folder, --link hard)": (exp(rel, "imagefolder") + ["--link", "hard"], False),
        "imagefolder (zip)": (exp(zpath, "imagefolder"), False),
        "300w-lp (folder)": (exp(rel, "300w-lp"), False),
        "300w-lp (zip)": (exp(zpath, "300w-lp"), False),
        "table (folder)": (exp(rel, "table"), False),
        "decode floor RGB": ([floor, rel, "--rgb"], False),
        "fsanet-npz (folder)": (exp(rel, "fsanet-npz"), False),
        "fsanet-npz (zip)": (exp(zpath, "fsanet-npz"), False),
    }
    if a.baseline:
        for k in [k for k in cases if k.split(" ")[0] in ("imagefolder", "300w-lp", "table", "fsanet-npz")]:
            cmd, mk = cases[k]
            cases[k + " [baseline]"] = ([a.baseline] + cmd[1:], mk)
    if a.only:
        keep = set(a.only.split(","))
        cases = {k: v for k, v in cases.items()
                 if k == "cp -r images" or (k == "decode floor RGB" and need_floor)
                 or k.split(" ")[0] in keep}

    def once(k):
        cmd, mk = cases[k]
        if os.path.exists(out):
            shutil.rmtree(out)
        if mk:
            os.makedirs(out)
        wall, cpu, stdout = run(cmd)
        if k == "decode floor RGB":
            # The floor times its decoding itself (after opening the release).
            m = re.search(r"([0-9.]+) s on", stdout)
            wall = float(m.group(1)) if m else wall
        return wall, cpu

    load0 = os.getloadavg()
    for k in cases:  # warm the page cache
        once(k)
    times = {k: [] for k in cases}
    cpus = {k: [] for k in cases}
    for _ in range(a.runs):
        for k in cases:
            w, c = once(k)
            times[k].append(w)
            cpus[k].append(c)
    if os.path.exists(out):
        shutil.rmtree(out)
    load1 = os.getloadavg()
    base = {k: ("decode floor RGB" if k.startswith("fsanet") else "cp -r images") for k in cases}
    print(f"load average before {load0[0]:.1f} / {load0[1]:.1f}, after {load1[0]:.1f} / {load1[1]:.1f}; "
          f"{os.cpu_count()} CPUs; {a.runs} rounds")
    print()
    print("| case | wall best | wall median | CPU median | ratio best/best | ratio median/median | CPU ratio |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for k in cases:
        b = base[k]
        best, med, cmed = min(times[k]), statistics.median(times[k]), statistics.median(cpus[k])
        if k in ("cp -r images", "decode floor RGB"):
            r = "—"
            print(f"| {k} | {best:.2f} | {med:.2f} | {cmed:.2f} | {r} | {r} | {r} |")
        else:
            print(f"| {k} | {best:.2f} | {med:.2f} | {cmed:.2f} | {best / min(times[b]):.2f}× "
                  f"| {med / statistics.median(times[b]):.2f}× "
                  f"| {cmed / max(statistics.median(cpus[b]), 1e-9):.2f}× |")
    print()
    print("baselines: imagefolder, 300w-lp, table against `cp -r images`; fsanet-npz against the decode floor "
          "(wall: its own timer; CPU: the whole process). Targets: 1.5×.")


if __name__ == "__main__":
    main()
