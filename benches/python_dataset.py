#!/usr/bin/env python3
"""One epoch over a release's train split, crop + resize to 224, through
``bengal_hp.HeadPoseDataset`` against the PIL + NumPy dataset a researcher would write
over ``bengal-hp export --to imagefolder``, with 1 and 2 worker processes, side by side
in one run. Prints images/s and each worker's peak memory (VmHWM); docs/benchmarks.md
holds the figures.

    bengal-hp synth --out /tmp/paper --scale paper --quiet
    bengal-hp export /tmp/paper --to imagefolder --out /tmp/paper-if --quiet
    python benches/python_dataset.py /tmp/paper /tmp/paper-if [--workers 1 2] [--limit N]
    pip install simplejpeg          # for the CPU table against libjpeg-turbo

First, CPU time per item in this one process (``time.process_time``, every thread
counted), side by side in interleaved rounds (the median round is printed):
libjpeg-turbo's decode alone of the same JPEG files (simplejpeg, the bytes read
beforehand), HeadPoseDataset's whole images (its own decode, zune-jpeg, with the file's
read and no crop or resize), its uint8 and float32 items, and the PIL dataset, with each
one's ratio to libjpeg-turbo's decode.

Workers are ``multiprocessing`` processes (spawn) that each unpickle the dataset and read
a contiguous share of the indices, as DataLoader workers do (torch is not needed); the
time runs from starting the pool to the last worker's return, so a worker's start-up
(opening the release, importing PIL) is counted for both datasets.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import platform
import resource
import time

import numpy as np

MARGIN = 0.6  # HeadPoseDataset's crop="loose", export --to fsanet-npz's default


class PilDataset:
    """What a researcher writes over the imagefolder export: PIL opens the JPEG, crops
    the face box grown by 0.6 per side (rounded outwards, clamped, as the export
    documents) and resizes with bilinear filtering; NumPy holds the result."""

    def __init__(self, folder: str, split: str, size: int):
        self.dir = os.path.join(folder, split)
        self.size = size
        with open(os.path.join(self.dir, "metadata.jsonl"), encoding="utf-8") as f:
            rows = [json.loads(line) for line in f]
        rows.sort(key=lambda r: r["file_name"])
        self.files = [r["file_name"] for r in rows]
        self.boxes = np.array([[r["bbox_x1"], r["bbox_y1"], r["bbox_x2"], r["bbox_y2"]] for r in rows])
        self.poses = np.array([[r["yaw"], r["pitch"], r["roll"]] for r in rows])

    def __len__(self):
        return len(self.files)

    def __getitem__(self, i):
        from PIL import Image

        img = Image.open(os.path.join(self.dir, self.files[i])).convert("RGB")
        w, h = img.size
        x1, y1, x2, y2 = self.boxes[i]
        bw, bh = x2 - x1, y2 - y1
        rect = (
            min(max(math.floor(x1 - MARGIN * bw), 0), w),
            min(max(math.floor(y1 - MARGIN * bh), 0), h),
            min(max(math.ceil(x2 + MARGIN * bw), 0), w),
            min(max(math.ceil(y2 + MARGIN * bh), 0), h),
        )
        img = img.crop(rect).resize((self.size, self.size), Image.BILINEAR)
        return np.asarray(img), self.poses[i]


def _work(ds, start, stop, batch):
    """One worker's share: every item read (by ``__getitems__`` in batches of
    ``batch`` when given, as DataLoader fetches a batch from a dataset that has it);
    a checksum so nothing is skipped."""
    total = 0
    if batch:
        for b in range(start, stop, batch):
            for img, target in ds.__getitems__(list(range(b, min(b + batch, stop)))):
                total += int(img[0, 0, 0]) + int(img.shape[0])
    else:
        for i in range(start, stop):
            img, target = ds[i]
            total += int(img[0, 0, 0]) + int(img.shape[0])
    return stop - start, total, peak_kib()


def peak_kib() -> int:
    """This process's peak resident set (VmHWM, KiB). Not ru_maxrss: Linux carries
    that over fork and exec, so a spawned worker would report its parent's peak."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def epoch(ds, workers: int, n: int, batch: int = 0):
    ctx = mp.get_context("spawn")
    bounds = [(k * n // workers, (k + 1) * n // workers) for k in range(workers)]
    t = time.perf_counter()
    with ctx.Pool(workers) as pool:
        out = pool.starmap(_work, [(ds, a, b, batch) for a, b in bounds])
    dt = time.perf_counter() - t
    assert sum(o[0] for o in out) == n
    return dt, [o[2] / 1024 for o in out]


def cpu_side_by_side(ours, ours_f32, pil, folder, split, n, rounds):
    """CPU ms per item of each reader, the median of ``rounds`` interleaved rounds."""
    try:
        import simplejpeg
    except ImportError:
        simplejpeg = None
        print("(simplejpeg is not installed: `pip install simplejpeg` for the libjpeg-turbo row)")
    blobs = []
    if simplejpeg is not None:
        images = os.path.join(folder, split)
        for name in pil.files[:n]:
            with open(os.path.join(images, name), "rb") as f:
                blobs.append(f.read())
    runs = []
    if simplejpeg is not None:
        runs.append(("libjpeg-turbo decode alone (simplejpeg)", lambda i: simplejpeg.decode_jpeg(blobs[i])))
    whole = ours_f32.__class__(ours.path, ours.split, crop=None)
    runs += [("HeadPoseDataset, whole image (zune-jpeg decode, no crop or resize)", lambda i: whole[i]),
             ("HeadPoseDataset, uint8", lambda i: ours[i]),
             ("HeadPoseDataset, float32 normalised", lambda i: ours_f32[i]),
             ("PIL + NumPy, uint8", lambda i: pil[i])]
    times = {name: [] for name, _ in runs}
    for _ in range(rounds):
        for name, f in runs:
            t = time.process_time()
            for i in range(n):
                f(i)
            times[name].append((time.process_time() - t) / n * 1000)
    print("| reader | CPU ms per item (median of %d rounds) | / decode |" % rounds)
    print("|---|---:|---:|")
    base = None
    for name, _ in runs:
        ms = sorted(times[name])[len(times[name]) // 2]
        base = ms if base is None and simplejpeg is not None else base
        ratio = f"{ms / base:.2f}x" if base else "-"
        print(f"| {name} | {ms:.3f} | {ratio} |", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("release")
    ap.add_argument("imagefolder", help="bengal-hp export RELEASE --to imagefolder --out DIR")
    ap.add_argument("--split", default="train")
    ap.add_argument("--size", type=int, default=224)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--limit", type=int, default=None, help="the first N images only")
    ap.add_argument("--batch", type=int, default=32,
                    help="also time HeadPoseDataset.__getitems__ in batches of N (0: no)")
    ap.add_argument("--cpu-items", type=int, default=1000,
                    help="items per round of the CPU table (0: no table)")
    ap.add_argument("--rounds", type=int, default=5, help="rounds of the CPU table")
    args = ap.parse_args()

    import bengal_hp

    ours = bengal_hp.HeadPoseDataset(args.release, args.split, crop="loose", size=args.size)
    pil = PilDataset(args.imagefolder, args.split, args.size)
    assert ours.names == pil.files, "the export's images are the release's"
    np.testing.assert_array_equal(ours.poses, pil.poses)
    n = len(ours) if args.limit is None else min(args.limit, len(ours))
    # The same crops: within a few levels (two JPEG decoders, two bilinear kernels).
    a, b = ours[0][0].astype(int), pil[0][0].astype(int)
    print(f"{n} images of {args.split}, {args.size}×{args.size}; first crop: mean |diff| "
          f"{np.abs(a - b).mean():.2f} levels; CPUs {os.cpu_count()}, {platform.python_version()}")
    try:
        import PIL

        print(f"Pillow {PIL.__version__}, NumPy {np.__version__}, bengal_hp {bengal_hp.__version__}")
    except ImportError:
        pass
    if args.cpu_items:
        ours_f32 = bengal_hp.HeadPoseDataset(args.release, args.split, crop="loose", size=args.size,
                                             output="float32")
        cpu_side_by_side(ours, ours_f32, pil, args.imagefolder, args.split,
                         min(args.cpu_items, n), args.rounds)
        print()
    print("| dataset | workers | seconds | images/s | peak RSS per worker (MiB) |")
    print("|---|---:|---:|---:|---|")
    rates = {}
    for w in args.workers:
        runs = [("HeadPoseDataset", ours, 0), ("PIL + NumPy", pil, 0)]
        if args.batch:
            runs.insert(1, (f"HeadPoseDataset, batches of {args.batch}", ours, args.batch))
        for name, ds, batch in runs:
            dt, peaks = epoch(ds, w, n, batch)
            rates[(name, w)] = n / dt
            print(f"| {name} | {w} | {dt:.1f} | {n / dt:.0f} | "
                  f"{', '.join(f'{p:.0f}' for p in peaks)} |", flush=True)
    for w in args.workers:
        for name, _, _ in runs[:-1]:
            print(f"{w} worker(s): {name} / PIL = {rates[(name, w)] / rates[('PIL + NumPy', w)]:.2f}x")


if __name__ == "__main__":
    main()
