#!/usr/bin/env bash
# `bengal-hp rederive` against the Python loop a researcher would write
# (benches/rederive_python.py: per image np.load, the image size, cv2.solvePnP +
# cv2.Rodrigues + cv2.RQDecomp3x3, one process), on a paper-scale synthetic release
# (12,894 heads, images 150-600 px), as a folder and as a zip.
#
#   pip install numpy opencv-python-headless==4.10.0.84 pillow
#   benches/rederive.sh            # RUNS=5 SCALE=paper SEED=1 WORK=/tmp/bengal-hp-bench
#
# Every command runs once untimed (warm page cache), then RUNS times, interleaved; the
# table gives the median wall time of the whole process with min-max, and its peak RSS.
# The ratio is the Python loop's median over the Rust median on the folder.
set -euo pipefail
cd "$(dirname "$0")/.."

RUNS=${RUNS:-5}
SCALE=${SCALE:-paper}
SEED=${SEED:-1}
WORK=${WORK:-${TMPDIR:-/tmp}/bengal-hp-bench}
TARGET=${CARGO_TARGET_DIR:-target}

cargo build --release --quiet --bin bengal-hp
BIN=$TARGET/release/bengal-hp

DIR=$WORK/$SCALE-$SEED/dir
ZIPD=$WORK/$SCALE-$SEED/zip
if [ ! -f "$DIR/synth_manifest.json" ]; then
  "$BIN" synth --out "$DIR" --scale "$SCALE" --seed "$SEED" --force -q
fi
if [ ! -f "$ZIPD/synth_manifest.json" ]; then
  "$BIN" synth --out "$ZIPD" --scale "$SCALE" --seed "$SEED" --zip --force -q
fi
REL=$DIR/Bengal-HP_RU
ZIP=$ZIPD/Bengal-HP_RU.zip

python3 - "$RUNS" "$REL" "$ZIP" "$BIN" <<'EOF'
import os, platform, statistics, subprocess, sys, time

runs, rel, zip_, binary = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4]
one = dict(os.environ, RAYON_NUM_THREADS="1")
cmds = [
    ("bengal-hp rederive (folder, all cores)", [binary, "rederive", rel, "--format", "json"], None),
    ("bengal-hp rederive (zip, all cores)", [binary, "rederive", zip_, "--format", "json"], None),
    ("bengal-hp rederive (folder, 1 thread)", [binary, "rederive", rel, "--format", "json"], one),
    ("python loop (np.load + PIL size + cv2 chain)", [sys.executable, "benches/rederive_python.py", rel], None),
]

def run(cmd, env):
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    _, status, ru = os.wait4(p.pid, 0)
    secs = time.perf_counter() - t0
    if status != 0:
        sys.exit(f"failed ({status}): {' '.join(cmd)}")
    return secs, ru.ru_maxrss / 1024.0

for _, cmd, env in cmds:
    run(cmd, env)  # warm-up
times = {name: [] for name, _, _ in cmds}
rss = {name: [] for name, _, _ in cmds}
for _ in range(runs):
    for name, cmd, env in cmds:
        s, m = run(cmd, env)
        times[name].append(s)
        rss[name].append(m)

n_images = sum(len(os.listdir(os.path.join(rel, d))) for d in ("train/images_train", "test/images_test"))
print(f"release: {rel} ({n_images} heads); {runs} runs each; {os.cpu_count()} cores; "
      f"{platform.python_implementation()} {platform.python_version()}; load avg {os.getloadavg()[0]:.1f}")
print()
print("| command | median s | min-max s | per image ms | peak RSS MB |")
print("|---|---|---|---|---|")
for name, _, _ in cmds:
    t = times[name]
    print(f"| {name} | {statistics.median(t):.3f} | {min(t):.3f}-{max(t):.3f} | "
          f"{1e3 * statistics.median(t) / n_images:.4f} | {max(rss[name]):.0f} |")
py = statistics.median(times[cmds[3][0]])
print()
for name, _, _ in cmds[:3]:
    print(f"python loop / {name}: {py / statistics.median(times[name]):.1f}x")
zr = statistics.median(times[cmds[1][0]]) / statistics.median(times[cmds[0][0]])
print(f"zip / folder: {zr:.2f}x")
EOF
