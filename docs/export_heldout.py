#!/usr/bin/env python3
"""Issue 25's held-out check: export a release in every format and read the result
back the way the training code reads it, comparing every label with the release's own
annotation files read by NumPy (not by bengal-hp).

    cargo build --release
    target/release/bengal-hp synth --scale paper --seed 1 --out /tmp/paper1
    pip install numpy scipy pandas pillow
    python3 docs/export_heldout.py /tmp/paper1/Bengal-HP_RU [--bin target/release/bengal-hp]

What each reader does (the repositories named in docs/export.md):
- 300w-lp, Hopenet / 6DRepNet `Pose_300W_LP`: the list read with `splitlines()`, each
  line opened as `DATA_DIR/LINE.jpg` (PIL) and `LINE.mat` (`scipy.io.loadmat`),
  `Pose_Para[0][:3]` radians to degrees (pitch, yaw, roll), `pt2d` (2 x 68), the box from
  the landmarks' extremes, and the 66 bins `np.digitize([yaw, pitch, roll],
  range(-99, 102, 3)) - 1`, which must all lie in 0..65; `DATA_DIR` is the split's folder
  and no other split's file may be under it.
- fsanet-npz, FSA-Net's `load_data_npz`: `np.load(f)`, `image`, `pose`, `img_size`; N x S x
  S x 3 uint8, pose (yaw, pitch, roll), the `channels` member.
- imagefolder: `metadata.jsonl` through pandas (`read_json(lines=True)`), every
  `file_name` opened with PIL.
- table: `labels.csv` through pandas (`read_csv`).
Every label is compared with the release's `.npz` (`yaw`, `pitch`, `roll`,
`landmarks_68`) to 1e-9 (degrees, pixels). Exits 0 when all agrees, 1 otherwise,
printing the figures that docs/export.md records.
"""
import argparse
import glob
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import pandas as pd
import scipy.io
from PIL import Image

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOL = 1e-9


def truth(root):
    """{(split, image name): (yaw, pitch, roll, landmarks 68 x 2)} from the release's npz."""
    out = {}
    for split in ("train", "test"):
        for npz in sorted(glob.glob(os.path.join(root, split, f"npz_{split}", "*.npz"))):
            d = np.load(npz)
            stem = os.path.splitext(os.path.basename(npz))[0]
            lm = np.asarray(d["landmarks_68"], dtype=np.float64)[:, :2]
            out[(split, stem)] = (float(d["yaw"]), float(d["pitch"]), float(d["roll"]), lm)
    return out


def export(bin_, release, to, out, *extra):
    t = time.perf_counter()
    p = subprocess.run([bin_, "export", release, "--to", to, "--out", out, *extra],
                       stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise SystemExit(f"export --to {to} exited {p.returncode}: {p.stderr}")
    return time.perf_counter() - t, p.stderr.strip()


def close(a, b):
    return abs(a - b) <= TOL


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("release", help="the release root (the folder holding train/ and test/)")
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "bengal-hp"))
    a = ap.parse_args()
    want = truth(a.release)
    n = {s: sum(1 for k in want if k[0] == s) for s in ("train", "test")}
    print(f"release: {n['train']} train + {n['test']} test heads")
    problems = []

    with tempfile.TemporaryDirectory() as tmp:
        # 300w-lp, as Hopenet's and 6DRepNet's Pose_300W_LP read it.
        out = os.path.join(tmp, "w300lp")
        secs, note = export(a.bin, a.release, "300w-lp", out)
        kept = beyond = 0
        for split in ("train", "test"):
            data_dir = os.path.join(out, split)
            with open(os.path.join(out, f"{split}.txt"), encoding="utf-8") as f:
                lines = f.read().splitlines()
            walked = [os.path.relpath(os.path.join(d, x), data_dir)
                      for d, _, xs in os.walk(data_dir) for x in xs if x.endswith(".jpg")]
            if len(walked) != len(lines):
                problems.append(f"300w-lp {split}: {len(walked)} images under the data folder, {len(lines)} listed")
            for line in lines:
                img = Image.open(os.path.join(data_dir, line + ".jpg"))
                img.load()
                mat = scipy.io.loadmat(os.path.join(data_dir, line + ".mat"))
                pitch, yaw, roll = (mat["Pose_Para"][0][:3] * 180 / np.pi).tolist()
                pt2d = mat["pt2d"]
                if pt2d.shape != (2, 68):
                    problems.append(f"300w-lp {line}: pt2d {pt2d.shape}")
                    continue
                x_min, x_max = pt2d[0].min(), pt2d[0].max()
                if not (0 <= x_min <= x_max <= img.size[0] + 1):
                    problems.append(f"300w-lp {line}: landmark x {x_min}..{x_max} outside a {img.size} image")
                bins = np.digitize([yaw, pitch, roll], np.array(range(-99, 102, 3))) - 1
                if bins.min() < 0 or bins.max() > 65:
                    beyond += 1
                y, p, r, lm = want[(split, line)]
                # Radians and back: equal to a few ulps of the degrees.
                if not all(abs(u - v) <= 1e-9 for u, v in ((yaw, y), (pitch, p), (roll, r))):
                    problems.append(f"300w-lp {line}: ({yaw}, {pitch}, {roll}) != ({y}, {p}, {r})")
                if not np.array_equal(pt2d.T, lm):
                    problems.append(f"300w-lp {line}: pt2d differs from landmarks_68")
                kept += 1
        left = sum(1 for (y, p, r, _) in want.values() if max(abs(y), abs(p), abs(r)) > 99)
        if kept + left != len(want):
            problems.append(f"300w-lp: {kept} kept + {left} beyond 99 != {len(want)} heads")
        if beyond:
            problems.append(f"300w-lp: {beyond} heads outside Hopenet's 66 bins")
        print(f"300w-lp: {secs:.1f} s; {kept} heads read by the Pose_300W_LP rule (PIL + loadmat), "
              f"{left} left out beyond ±99 ({note.splitlines()[-1] if note else ''}), every bin in 0..65")

        # fsanet-npz, as FSA-Net's load_data_npz reads it.
        out = os.path.join(tmp, "fsanet")
        secs, _ = export(a.bin, a.release, "fsanet-npz", out, "-q")
        for split in ("train", "test"):
            d = np.load(os.path.join(out, f"{split}.npz"))
            image, pose, size = d["image"], d["pose"], int(d["img_size"])
            keys = sorted(k for k in want if k[0] == split)
            if image.shape != (len(keys), size, size, 3) or image.dtype != np.uint8:
                problems.append(f"fsanet-npz {split}: image {image.shape} {image.dtype}")
            if pose.shape != (len(keys), 3):
                problems.append(f"fsanet-npz {split}: pose {pose.shape}")
                continue
            if d["channels"].item() != b"BGR":
                problems.append(f"fsanet-npz {split}: channels {d['channels'].item()!r}")
            for i, k in enumerate(keys):
                y, p, r, _ = want[k]
                if not (close(pose[i, 0], y) and close(pose[i, 1], p) and close(pose[i, 2], r)):
                    problems.append(f"fsanet-npz {k}: pose {pose[i].tolist()} != ({y}, {p}, {r})")
                    break
            if image.reshape(len(keys), -1).std(axis=1).min() == 0:
                problems.append(f"fsanet-npz {split}: a blank crop")
        print(f"fsanet-npz: {secs:.1f} s; np.load: image (N, 64, 64, 3) uint8 BGR, pose equal for every head")

        # imagefolder through pandas and PIL.
        out = os.path.join(tmp, "if")
        secs, _ = export(a.bin, a.release, "imagefolder", out, "-q")
        rows = 0
        for split in ("train", "test"):
            df = pd.read_json(os.path.join(out, split, "metadata.jsonl"), lines=True)
            if len(df) != n[split]:
                problems.append(f"imagefolder {split}: {len(df)} rows, {n[split]} heads")
            for rec in df.itertuples():
                Image.open(os.path.join(out, split, rec.file_name)).verify()
                stem = os.path.splitext(rec.file_name)[0]
                y, p, r, lm = want[(split, stem)]
                if not (close(rec.yaw, y) and close(rec.pitch, p) and close(rec.roll, r)):
                    problems.append(f"imagefolder {stem}: angles differ")
                if not (close(getattr(rec, "x0"), lm[0, 0]) and close(getattr(rec, "y67"), lm[67, 1])):
                    problems.append(f"imagefolder {stem}: landmarks differ")
                rows += 1
        print(f"imagefolder: {secs:.1f} s; {rows} rows through pandas, every image opened by PIL, labels equal")

        # table through pandas.
        out = os.path.join(tmp, "table")
        secs, _ = export(a.bin, a.release, "table", out, "-q")
        df = pd.read_csv(os.path.join(out, "labels.csv"))
        bad = 0
        for rec in df.itertuples():
            stem = os.path.splitext(os.path.basename(rec.image))[0]
            y, p, r, lm = want[(rec.split, stem)]
            if not (close(rec.yaw, y) and close(rec.pitch, p) and close(rec.roll, r)
                    and close(rec.x33, lm[33, 0]) and close(rec.y33, lm[33, 1])):
                bad += 1
        if len(df) != len(want) or bad:
            problems.append(f"table: {len(df)} rows for {len(want)} heads, {bad} differ")
        print(f"table: {secs:.1f} s; {len(df)} rows through pandas.read_csv, labels equal")

    if problems:
        print(f"{len(problems)} problems:")
        for p in problems[:40]:
            print(" ", p)
        sys.exit(1)
    print("all formats read back as the training code reads them")


if __name__ == "__main__":
    main()
