#!/usr/bin/env python3
"""The script a researcher would write instead of `bengal-hp verify --deep` +
`bengal-hp rederive`: the Python baseline of docs/benchmarks.md (issue 7).

    pip install opencv-python-headless==4.10.0.84 numpy
    python3 benches/baseline.py RELEASE [--workers 2]

RELEASE is a release root folder or a .zip holding one (read in place with zipfile).
It reads both CSVs, checks uploader disjointness, pairs images and npz files by stem,
decodes every image (cv2.imread / cv2.imdecode), np.load()s every npz and checks the
shapes and finiteness of landmarks, bbox and angles, re-derives the angles with
cv2.solvePnP + cv2.Rodrigues + cv2.RQDecomp3x3 and the mirror fix, and prints the
counts and the MAE between stored and derived angles. Key and column names are the
synthetic release's (landmarks_68, bbox, pitch/yaw/roll; uploader): a researcher
would hard-code theirs. With --workers N the per-image work runs in a
multiprocessing pool of N processes.
"""
import argparse
import csv
import io
import os
import sys
import time
import zipfile
from multiprocessing import Pool

import cv2
import numpy as np

cv2.setNumThreads(1)
MODEL = np.array([(0.0, 0.0, 0.0), (0.0, -330.0, -65.0), (-225.0, 170.0, -135.0),
                  (225.0, 170.0, -135.0), (-150.0, -150.0, -125.0), (150.0, -150.0, -125.0)])
SIX = [30, 8, 36, 45, 48, 54]
SPLITS = {"train": ("train/images_train", "train/npz_train"),
          "test": ("test/images_test", "test/npz_test")}

_ZIP = None  # per-process zip handle
REL = None  # the release, per process


class Release:
    def __init__(self, path):
        self.path = path
        self.is_zip = path.endswith(".zip")
        if self.is_zip:
            z = zipfile.ZipFile(path)
            names = [n for n in z.namelist() if not n.endswith("/")]
            roots = [n[: -len("train.csv")] for n in names if n.endswith("train.csv")]
            self.prefix = roots[0]
            self.names = [n[len(self.prefix):] for n in names if n.startswith(self.prefix)]
        else:
            self.prefix = path.rstrip("/") + "/"
            self.names = []
            for d in ["train.csv", "test.csv"]:
                self.names.append(d)
            for img_dir, npz_dir in SPLITS.values():
                for d in (img_dir, npz_dir):
                    self.names += [d + "/" + f for f in os.listdir(self.prefix + d)]

    def read(self, rel):
        global _ZIP
        if self.is_zip:
            if _ZIP is None:
                _ZIP = zipfile.ZipFile(self.path)
            return _ZIP.read(self.prefix + rel)
        with open(self.prefix + rel, "rb") as f:
            return f.read()


def derive(pts, w, h):
    cam = np.array([[w, 0, w / 2], [0, w, h / 2], [0, 0, 1]], dtype=np.float64)
    _, rvec, _ = cv2.solvePnP(MODEL, pts, cam, np.zeros((4, 1)), flags=cv2.SOLVEPNP_ITERATIVE)
    r, _ = cv2.Rodrigues(rvec)
    angles = np.array(cv2.RQDecomp3x3(r)[0])
    angles = (angles + 180.0) % 360.0 - 180.0
    for i in (0, 2):
        if angles[i] > 90:
            angles[i] = 180 - angles[i]
        elif angles[i] < -90:
            angles[i] = -180 - angles[i]
    return angles


def init(path):
    global REL, _ZIP
    REL = Release(path)
    _ZIP = None  # a forked worker must not share its parent's file offset


def work(job):
    release = REL
    img_rel, npz_rel = job
    problems = []
    if release.is_zip:
        buf = np.frombuffer(release.read(img_rel), np.uint8)
        img = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    else:
        img = cv2.imread(release.prefix + img_rel)
    if img is None:
        return None, [img_rel + ": unreadable"]
    h, w = img.shape[:2]
    if release.is_zip:
        d = np.load(io.BytesIO(release.read(npz_rel)))
    else:
        d = np.load(release.prefix + npz_rel)
    lm = d["landmarks_68"]
    bbox = d["bbox"]
    stored = np.array([float(d["pitch"]), float(d["yaw"]), float(d["roll"])])
    if lm.shape not in ((68, 2), (68, 3)) or bbox.shape != (4,):
        problems.append(npz_rel + ": bad shape")
    if not (np.isfinite(lm).all() and np.isfinite(bbox).all() and np.isfinite(stored).all()):
        problems.append(npz_rel + ": not finite")
        return None, problems
    pts = np.ascontiguousarray(lm[SIX, :2], dtype=np.float64)
    derived = derive(pts, w, h)
    return (stored, derived), problems


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("release")
    ap.add_argument("--workers", type=int, default=1)
    a = ap.parse_args()
    t0 = time.perf_counter()
    init(a.release)
    rel = REL
    uploaders = {}
    rows = {}
    for split in SPLITS:
        reader = csv.DictReader(io.StringIO(rel.read(split + ".csv").decode("utf-8-sig")))
        rs = list(reader)
        rows[split] = len(rs)
        uploaders[split] = {r["uploader"] for r in rs}
    disjoint = not (uploaders["train"] & uploaders["test"])
    jobs, orphans = [], 0
    heads = {}
    for split, (img_dir, npz_dir) in SPLITS.items():
        imgs = {os.path.splitext(n[len(img_dir) + 1:])[0]: n for n in rel.names if n.startswith(img_dir + "/")}
        npzs = {os.path.splitext(n[len(npz_dir) + 1:])[0]: n for n in rel.names if n.startswith(npz_dir + "/")}
        heads[split] = len(imgs)
        orphans += len(set(imgs) ^ set(npzs))
        jobs += [(imgs[s], npzs[s]) for s in sorted(set(imgs) & set(npzs))]
    if a.workers > 1:
        with Pool(a.workers, initializer=init, initargs=(a.release,)) as pool:
            results = pool.map(work, jobs, chunksize=64)
    else:
        results = [work(j) for j in jobs]
    pairs = [r for r, _ in results if r is not None]
    problems = sum(len(p) for _, p in results)
    stored = np.array([p[0] for p in pairs])
    derived = np.array([p[1] for p in pairs])
    err = np.abs((stored - derived + 180.0) % 360.0 - 180.0)
    mae = err.mean(axis=0)
    elapsed = time.perf_counter() - t0
    print(f"heads {heads['train']}/{heads['test']}, sources {rows['train']}/{rows['test']}, "
          f"uploaders {len(uploaders['train'])}/{len(uploaders['test'])}, disjoint {disjoint}, "
          f"orphans {orphans}, problems {problems}")
    print(f"MAE stored vs derived: pitch {mae[0]:.3f} yaw {mae[1]:.3f} roll {mae[2]:.3f}")
    print(f"elapsed {elapsed:.3f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
