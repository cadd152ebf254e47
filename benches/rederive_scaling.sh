#!/usr/bin/env bash
# How `bengal-hp rederive` grows with the release: wall time (median, min-max of RUNS runs
# after one untimed warm-up) and peak RSS at 0.25x, 1x and 4x paper scale (3,224, 12,894
# and 51,576 heads), folders written by `bengal-hp synth` into WORK (kept for later runs).
#
#   benches/rederive_scaling.sh      # RUNS=5 SCALES="3224 paper 51576" WORK=/tmp/bengal-hp-bench
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${RUNS:-5}
SCALES=${SCALES:-3224 paper 51576}
WORK=${WORK:-${TMPDIR:-/tmp}/bengal-hp-bench}
TARGET=${CARGO_TARGET_DIR:-target}
cargo build --release --quiet --bin bengal-hp
for s in $SCALES; do
  d=$WORK/$s-1/dir
  [ -f "$d/synth_manifest.json" ] || "$TARGET/release/bengal-hp" synth --out "$d" --scale "$s" --seed 1 --force -q
done
python3 - "$RUNS" "$TARGET/release/bengal-hp" "$WORK" $SCALES <<'PY'
import os, statistics, subprocess, sys, time
runs, binary, work, scales = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4:]
def run(cmd):
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, ru = os.wait4(p.pid, 0)
    if status:
        sys.exit(f"failed: {cmd}")
    return time.perf_counter() - t0, ru.ru_maxrss / 1024
print(f"{runs} runs each; {os.cpu_count()} cores; load avg {os.getloadavg()[0]:.1f}")
print("| heads | median s | min-max s | per image ms | peak RSS MB |")
print("|---|---|---|---|---|")
for s in scales:
    rel = os.path.join(work, f"{s}-1", "dir", "Bengal-HP_RU")
    n = sum(len(os.listdir(os.path.join(rel, d))) for d in ("train/images_train", "test/images_test"))
    cmd = [binary, "rederive", rel, "--format", "json"]
    run(cmd)
    res = [run(cmd) for _ in range(runs)]
    t = [r[0] for r in res]
    print(f"| {n} | {statistics.median(t):.3f} | {min(t):.3f}-{max(t):.3f} | "
          f"{1e3 * statistics.median(t) / n:.4f} | {max(r[1] for r in res):.0f} |")
PY
