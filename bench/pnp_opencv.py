#!/usr/bin/env python3
"""Times the paper's OpenCV call chain per image from Python, on the inputs of
fixtures/pnp/solvepnp.csv: cv2.solvePnP(SOLVEPNP_ITERATIVE) + cv2.Rodrigues +
cv2.RQDecomp3x3 (+ the camera matrix built per image, as the pipeline does).

    pip install opencv-python-headless==4.10.0.84 numpy
    python3 bench/pnp_opencv.py

Compare with `cargo bench --bench pnp`. OpenCV is pinned to one thread.
"""
import csv
import os
import time

import cv2
import numpy as np

cv2.setNumThreads(1)
HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = np.array([(0.0, 0.0, 0.0), (0.0, -330.0, -65.0), (-225.0, 170.0, -135.0),
                  (225.0, 170.0, -135.0), (-150.0, -150.0, -125.0), (150.0, -150.0, -125.0)])


def main():
    cases = []
    with open(os.path.join(HERE, "..", "fixtures", "pnp", "solvepnp.csv")) as f:
        for row in csv.DictReader(f):
            pts = np.array([[float(row[f"u{i}"]), float(row[f"v{i}"])] for i in range(6)], dtype=np.float64)
            cases.append((pts, int(row["width"]), int(row["height"])))

    def chain(pts, w, h):
        cam = np.array([[w, 0, w / 2], [0, w, h / 2], [0, 0, 1]], dtype=np.float64)
        _, rvec, tvec = cv2.solvePnP(MODEL, pts, cam, np.zeros((4, 1)), flags=cv2.SOLVEPNP_ITERATIVE)
        R, _ = cv2.Rodrigues(rvec)
        return cv2.RQDecomp3x3(R)[0]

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
