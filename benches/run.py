#!/usr/bin/env python3
"""Runs the issue-7 benchmarks and prints a Markdown table: median wall time of N
runs with min–max, and peak RSS, for bengal-hp and the Python baseline, on a
paper-scale synthetic release as a folder and as a zip.

    cargo build --release --benches
    pip install opencv-python-headless==4.10.0.84 numpy
    python3 benches/run.py [--runs 5] [--scale paper] [--work /tmp/bhp-bench]

Every figure comes from this one run on this machine, so the ratios compare like
with like. The page cache is warm (each release is read once before timing).

The ratios (verify --deep against both decode floors, zip against folder) are then
compared with the ones committed in benches/ratios.json (the figures of
docs/benchmarks.md): one that moved by more than 15% either way is flagged, and the
script exits 1. `--write-ratios` records this run's ratios there instead.
"""
import argparse
import glob
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target", "release", "bengal-hp")
RATIOS = os.path.join(ROOT, "benches", "ratios.json")
#: How far a ratio may move against the committed one before it is flagged.
TOLERANCE = 0.15


def check_ratios(ratios, write):
    """Compares `ratios` with benches/ratios.json (or writes them there). Returns the
    names of the ratios that moved by more than TOLERANCE."""
    if write:
        with open(RATIOS, "w") as f:
            json.dump({k: round(v, 3) for k, v in sorted(ratios.items())}, f, indent=1)
            f.write("\n")
        print(f"wrote {RATIOS}")
        return []
    try:
        with open(RATIOS) as f:
            committed = json.load(f)
    except FileNotFoundError:
        print(f"(no {RATIOS}: nothing to compare with; --write-ratios records this run)")
        return []
    moved = []
    print()
    print("| ratio | committed | this run | move |")
    print("| --- | ---: | ---: | ---: |")
    for k in sorted(ratios):
        if k not in committed:
            continue
        move = ratios[k] / committed[k] - 1
        flag = abs(move) > TOLERANCE
        if flag:
            moved.append(k)
        print(f"| {k} | {committed[k]:.2f} | {ratios[k]:.2f} | {move:+.0%}{' **FLAGGED**' if flag else ''} |")
    return moved


def bench_exe(name):
    """The newest build of a `benches/NAME.rs` target (cargo keeps older ones beside it)."""
    exe = glob.glob(os.path.join(ROOT, "target", "release", "deps", f"{name}-*"))
    exe = [e for e in exe if os.access(e, os.X_OK) and not e.endswith(".d")]
    if not exe:
        sys.exit("build the benches first: cargo build --release --benches")
    return max(exe, key=os.path.getmtime)


def run(cmd):
    """Wall seconds, CPU seconds (user + system) and peak RSS (MiB) of one run of
    cmd, measured by the `peak_rss` helper (see benches/peak_rss.rs for why not
    from here)."""
    p = subprocess.run([bench_exe("peak_rss")] + cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    if p.returncode != 0:
        sys.exit(f"peak_rss failed on {' '.join(cmd)}:\n{p.stderr.decode(errors='replace')}")
    wall, cpu, rss_kib, code = p.stdout.decode().split()
    if int(code) not in (0, 1):
        sys.exit(f"{' '.join(cmd)} exited {code}:\n{p.stderr.decode(errors='replace')}")
    return float(wall), float(cpu), int(rss_kib) / 1024.0


def bench_group(cmds, runs, table):
    """Runs every (label, cmd) `runs` times, interleaved (round after round), so
    that a slow spell on a shared machine falls on all of them alike. Returns
    the median wall time of each label."""
    results = {label: [] for label, _ in cmds}
    for _ in range(runs):
        for label, cmd in cmds:
            results[label].append(run(cmd))
    medians = {}
    for label, _ in cmds:
        walls = [r[0] for r in results[label]]
        cpu = statistics.median(r[1] for r in results[label])
        rss = max(r[2] for r in results[label])
        med = statistics.median(walls)
        medians[label] = med
        table.append((label, med, min(walls), max(walls), cpu, rss))
        print(f"{label}: median {med:.2f} s ({min(walls):.2f}–{max(walls):.2f}), CPU {cpu:.2f} s, "
              f"peak RSS {rss:.0f} MiB", file=sys.stderr)
    return medians


def decode_floor_cmd(release, *extra):
    return [bench_exe("decode_floor"), release, *extra]


def synth(work, scale, zip_):
    out = os.path.join(work, f"{scale}{'-zip' if zip_ else ''}")
    if not os.path.exists(out):
        cmd = [BIN, "synth", "--out", out, "--scale", scale, "--quiet"] + (["--zip"] if zip_ else [])
        subprocess.run(cmd, check=True)
    return os.path.join(out, "Bengal-HP_RU.zip" if zip_ else "Bengal-HP_RU")


def warm(path):
    if os.path.isdir(path):
        for dp, _, fs in os.walk(path):
            for f in fs:
                with open(os.path.join(dp, f), "rb") as fh:
                    while fh.read(1 << 20):
                        pass
    else:
        with open(path, "rb") as fh:
            while fh.read(1 << 20):
                pass


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--scale", default="paper")
    ap.add_argument("--work", default="/tmp/bhp-bench")
    ap.add_argument("--scaling", default="", help="extra scales for the growth table, e.g. 3224,51576")
    ap.add_argument("--skip-python", action="store_true")
    ap.add_argument("--write-ratios", action="store_true",
                    help="record this run's ratios in benches/ratios.json instead of comparing")
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    py = [sys.executable, os.path.join(ROOT, "bench", "baseline.py")]
    rows = []
    figures = {}
    for zip_ in (False, True):
        rel = synth(a.work, a.scale, zip_)
        warm(rel)
        kind = "zip" if zip_ else "dir"
        cmds = [
            ("floor", f"{kind}: decode floor (read + strict decode of every JPEG, luma, all cores)",
             decode_floor_cmd(rel)),
            ("floor_rgb", f"{kind}: for comparison: the same decode to RGB (not used by verify)",
             decode_floor_cmd(rel, "--rgb")),
            ("verify", f"{kind}: bengal-hp verify (headers)", [BIN, "verify", rel, "-q"]),
            ("deep", f"{kind}: bengal-hp verify --deep", [BIN, "verify", rel, "--deep", "-q"]),
            ("rederive", f"{kind}: bengal-hp rederive", [BIN, "rederive", rel, "-q"]),
        ]
        if not a.skip_python:
            cmds += [
                ("py1", f"{kind}: Python baseline, 1 process", py + [rel]),
                ("py2", f"{kind}: Python baseline, 2 workers", py + [rel, "--workers", "2"]),
            ]
        med = bench_group([(label, cmd) for _, label, cmd in cmds], a.runs, rows)
        for key, label, _ in cmds:
            figures[kind, key] = med[label]
    print(f"| run ({a.scale} scale, {a.runs} runs, interleaved) | median s | min–max s | CPU s | peak RSS MiB |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for label, med, lo, hi, cpu, rss in rows:
        print(f"| {label} | {med:.2f} | {lo:.2f}–{hi:.2f} | {cpu:.2f} | {rss:.0f} |")
    print()
    for kind in ("dir", "zip"):
        f = lambda k: figures[kind, k]
        both = f("deep") + f("rederive")
        print(f"- {kind}: verify --deep / decode floor = {f('deep') / f('floor'):.2f}×")
        if not a.skip_python:
            print(f"- {kind}: one-process baseline / (verify --deep + rederive) = {f('py1') / both:.2f}×")
            print(f"- {kind}: 2-worker baseline / (verify --deep + rederive) = {f('py2') / both:.2f}×")
            print(f"- {kind}: one-process baseline / verify (headers) = {f('py1') / f('verify'):.1f}×")
    for k in ("verify", "deep", "rederive"):
        print(f"- zip / dir, {k}: {figures['zip', k] / figures['dir', k]:.2f}×")
    ratios = {}
    for kind in ("dir", "zip"):
        ratios[f"{kind}: verify --deep / luma floor"] = figures[kind, "deep"] / figures[kind, "floor"]
        ratios[f"{kind}: verify --deep / RGB floor"] = figures[kind, "deep"] / figures[kind, "floor_rgb"]
    for k in ("verify", "deep", "rederive"):
        ratios[f"zip / dir, {k}"] = figures["zip", k] / figures["dir", k]
    moved = check_ratios(ratios, a.write_ratios)
    if a.scaling:
        print()
        print("| scale (heads) | verify s | verify peak RSS MiB | verify --deep s | --deep peak RSS MiB |")
        print("| ---: | ---: | ---: | ---: | ---: |")
        for sc in a.scaling.split(","):
            rel = synth(a.work, sc, False)
            warm(rel)
            t = []
            for extra in ([], ["--deep"]):
                w = [run([BIN, "verify", rel, "-q"] + extra) for _ in range(max(1, a.runs // 2))]
                t.append((statistics.median(x[0] for x in w), max(x[2] for x in w)))
            print(f"| {sc} | {t[0][0]:.2f} | {t[0][1]:.0f} | {t[1][0]:.2f} | {t[1][1]:.0f} |")
    if moved:
        print(f"\n{len(moved)} ratio(s) moved by more than {TOLERANCE:.0%}: {', '.join(moved)}")
        sys.exit(1)


if __name__ == "__main__":
    main()
