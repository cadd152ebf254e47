#!/usr/bin/env python3
"""The Python loop a researcher would write instead of `bengal-hp rederive`: one process,
per head image np.load of its npz, the image size, cv2.solvePnP(SOLVEPNP_ITERATIVE) +
cv2.Rodrigues + cv2.RQDecomp3x3, the paper's mirror fix, and the error against the stored
angles; then MAE per axis and the share within the tolerance.

    pip install numpy opencv-python-headless==4.10.0.84 pillow
    python3 benches/rederive_python.py RELEASE_DIR [--size pil|imread] [--out FILE.csv]

RELEASE_DIR is the folder holding train.csv, test.csv, train/ and test/. The image size is
read from the header with Pillow (--size pil, the default: the fair, fast choice) or by
decoding with cv2.imread (--size imread, what many scripts do). --out writes the same
per-sample CSV as `bengal-hp rederive --out`, to compare the two. OpenCV is pinned to one
thread. The last line printed is the wall time of the loop in seconds.
"""
import argparse
import csv
import math
import os
import sys
import time

import cv2
import numpy as np

cv2.setNumThreads(1)

MODEL = np.array([(0.0, 0.0, 0.0), (0.0, -330.0, -65.0), (-225.0, 170.0, -135.0),
                  (225.0, 170.0, -135.0), (-150.0, -150.0, -125.0), (150.0, -150.0, -125.0)])
SIX = [30, 8, 36, 45, 48, 54]
IMAGE_EXT = (".jpg", ".jpeg", ".png", ".webp")
SPLITS = [("train", "train/images_train", "train/npz_train"),
          ("test", "test/images_test", "test/npz_test")]


def mirror(a):
    a = (a + 180.0) % 360.0 - 180.0
    if a > 90.0:
        return 180.0 - a
    if a < -90.0:
        return -180.0 - a
    return a


def wrap(a):
    return (a + 180.0) % 360.0 - 180.0


def landmarks_of(z):
    for k in ("landmarks_68", "landmarks", "lm68", "kps"):
        if k in z.files:
            return z[k]
    for k in z.files:
        a = z[k]
        if a.ndim == 2 and a.shape[0] == 68 and a.shape[1] in (2, 3):
            return a
    raise KeyError("no (68, 2|3) landmark array")


def stored_of(z):
    if all(k in z.files for k in ("pitch", "yaw", "roll")):
        return float(z["pitch"]), float(z["yaw"]), float(z["roll"])
    return None


def size_fn(how):
    if how == "pil":
        from PIL import Image

        def size(path):
            with Image.open(path) as im:
                return im.size
        return size

    def size(path):
        im = cv2.imread(path)
        return im.shape[1], im.shape[0]
    return size


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("release")
    ap.add_argument("--size", choices=["pil", "imread"], default="pil")
    ap.add_argument("--tolerance", type=float, default=1.0)
    ap.add_argument("--out")
    args = ap.parse_args()
    size = size_fn(args.size)
    dist = np.zeros((4, 1))
    rows = []
    errs = [[], [], []]
    within = 0
    start = time.perf_counter()
    for split, img_dir, npz_dir in SPLITS:
        images = sorted(f for f in os.listdir(os.path.join(args.release, img_dir))
                        if f.lower().endswith(IMAGE_EXT))
        for image in images:
            stem = os.path.splitext(image)[0]
            try:
                with np.load(os.path.join(args.release, npz_dir, stem + ".npz")) as z:
                    lm = np.asarray(landmarks_of(z), dtype=np.float64)
                    stored = stored_of(z)
                w, h = size(os.path.join(args.release, img_dir, image))
                cam = np.array([[w, 0, w / 2], [0, w, h / 2], [0, 0, 1]], dtype=np.float64)
                pts = np.ascontiguousarray(lm[SIX, :2])
                _, rvec, tvec = cv2.solvePnP(MODEL, pts, cam, dist, flags=cv2.SOLVEPNP_ITERATIVE)
                rmat, _ = cv2.Rodrigues(rvec)
                raw = cv2.RQDecomp3x3(rmat)[0]
                derived = (mirror(raw[0]), wrap(raw[1]), mirror(raw[2]))
                status = "ok" if tvec[2, 0] > 0 else "behind_camera"
            except Exception as e:  # a researcher's loop skips what it cannot read
                rows.append((split, image, None, None, f"failed: {e}"))
                continue
            if stored is not None:
                e = [abs(wrap(s - d)) for s, d in zip(stored, derived)]
                for k in range(3):
                    errs[k].append(e[k])
                within += all(v <= args.tolerance for v in e)
            rows.append((split, image, stored, derived, status))
    secs = time.perf_counter() - start
    n = len(rows)
    compared = len(errs[0])
    mae = [sum(e) / compared if compared else math.nan for e in errs]
    print(f"opencv {cv2.__version__} numpy {np.__version__}: {n} samples, {compared} compared, "
          f"MAE pitch/yaw/roll {mae[0]:.4f}/{mae[1]:.4f}/{mae[2]:.4f} deg, "
          f"within {args.tolerance} deg: {within / max(compared, 1):.4f} (size via {args.size})",
          file=sys.stderr)
    if args.out:
        with open(args.out, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["split", "image", "stored_pitch", "stored_yaw", "stored_roll",
                        "derived_pitch", "derived_yaw", "derived_roll", "status"])
            for split, image, s, d, status in rows:
                w.writerow([split, image] + (list(s) if s else ["", "", ""])
                           + (list(d) if d else ["", "", ""]) + [status])
    print(f"{secs:.4f}")


if __name__ == "__main__":
    main()
