#!/usr/bin/env python3
"""Times the paper's OpenCV call chain per image from Python, on the inputs of
fixtures/pnp/solvepnp.csv: cv2.solvePnP(SOLVEPNP_ITERATIVE) + cv2.Rodrigues +
cv2.RQDecomp3x3 (+ the camera matrix built per image, as the pipeline does).

    pip install opencv-python-headless==4.10.0.84 numpy pillow
    python3 benches/pnp_opencv.py

Compare with `cargo bench --bench pnp`. OpenCV is pinned to one thread.

Whole-release mode (the Python baseline of `bengal-hp rederive`):

    python3 benches/pnp_opencv.py --release DIR [--key landmarks]

walks DIR/train/npz_train and DIR/test/npz_test; per annotation it does np.load, reads
the head image's size (PIL header read when Pillow is installed, else cv2.imread), picks
the six landmarks (0-based iBUG 30, 8, 36, 45, 48, 54) and runs the same chain. It prints
the wall time of the whole loop in one process.
"""
import argparse
import csv
import glob
import os
import time

import cv2
import numpy as np

cv2.setNumThreads(1)
HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = np.array([(0.0, 0.0, 0.0), (0.0, -330.0, -65.0), (-225.0, 170.0, -135.0),
                  (225.0, 170.0, -135.0), (-150.0, -150.0, -125.0), (150.0, -150.0, -125.0)])


SIX = [30, 8, 36, 45, 48, 54]
KEYS = ["landmarks", "landmarks_68", "landmarks68", "lm68", "lms", "kps"]


def chain(pts, w, h):
    cam = np.array([[w, 0, w / 2], [0, w, h / 2], [0, 0, 1]], dtype=np.float64)
    _, rvec, tvec = cv2.solvePnP(MODEL, pts, cam, np.zeros((4, 1)), flags=cv2.SOLVEPNP_ITERATIVE)
    R, _ = cv2.Rodrigues(rvec)
    return cv2.RQDecomp3x3(R)[0]


def image_size_fn():
    try:
        from PIL import Image

        def size(path):
            with Image.open(path) as im:
                return im.size

        return size, "PIL header"
    except ImportError:
        def size(path):
            im = cv2.imread(path)
            return im.shape[1], im.shape[0]

        return size, "cv2.imread"


def landmarks_of(npz, key):
    if key:
        return npz[key]
    for k in KEYS:
        if k in npz.files:
            return npz[k]
    for k in npz.files:
        a = npz[k]
        if a.ndim == 2 and a.shape[0] == 68 and a.shape[1] in (2, 3):
            return a
    raise KeyError("no (68, 2|3) landmark array")


def run_release(root, key):
    size, how = image_size_fn()
    splits = [("train/npz_train", "train/images_train"), ("test/npz_test", "test/images_test")]
    files = []
    for npz_dir, img_dir in splits:
        for f in sorted(glob.glob(os.path.join(root, npz_dir, "*.npz"))):
            files.append((f, os.path.join(root, img_dir)))
    n = failed = 0
    start = time.perf_counter()
    for f, img_dir in files:
        stem = os.path.splitext(os.path.basename(f))[0]
        try:
            with np.load(f) as z:
                lm = np.asarray(landmarks_of(z, key), dtype=np.float64)
            img = next(p for p in (os.path.join(img_dir, stem + e) for e in (".jpg", ".jpeg", ".png", ".webp"))
                       if os.path.exists(p))
            w, h = size(img)
            chain(np.ascontiguousarray(lm[SIX, :2]), w, h)
            n += 1
        except Exception:
            failed += 1
    secs = time.perf_counter() - start
    print(f"opencv {cv2.__version__} python rederive of {root}: {n} solved, {failed} failed, "
          f"{secs:.3f} s wall ({how}), {1e3 * secs / max(n + failed, 1):.3f} ms per sample (1 process)")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--release", help="time a whole release instead of the reference inputs")
    ap.add_argument("--key", help="npz key of the 68 landmarks (default: detect)")
    args = ap.parse_args()
    if args.release:
        run_release(args.release, args.key)
        return
    cases = []
    with open(os.path.join(HERE, "..", "fixtures", "pnp", "solvepnp.csv")) as f:
        for row in csv.DictReader(f):
            pts = np.array([[float(row[f"u{i}"]), float(row[f"v{i}"])] for i in range(6)], dtype=np.float64)
            cases.append((pts, int(row["width"]), int(row["height"])))

    for c in cases:  # warm-up
        chain(*c)
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < 3.0:
        for c in cases:
            chain(*c)
        n += len(cases)
    secs = time.perf_counter() - start
    print(f"opencv {cv2.__version__} from Python: {n} chains in {secs:.3f} s = {n / secs:.0f} per s, "
          f"{1e6 * secs / n:.1f} us per image (1 thread)")


if __name__ == "__main__":
    main()
