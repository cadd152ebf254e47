"""A typed use of bengal_hp: `mypy --strict python/examples/typed_example.py` is clean
(CI runs it). It reads the mini release, builds a dataset and scores a model."""

from __future__ import annotations

import numpy as np

import bengal_hp


def mean_abs_yaw(path: str) -> float:
    rel = bengal_hp.open(path)
    poses: np.ndarray = rel.poses("test")
    return float(np.abs(poses[:, 0]).mean())


def first_crop(path: str) -> tuple[int, ...]:
    ds = bengal_hp.HeadPoseDataset(path, "train", crop="loose", size=64)
    image, target = ds[0]
    return tuple(int(v) for v in np.shape(image))


def score(path: str, predictions: str) -> float:
    report = bengal_hp.evaluate(bengal_hp.open(path), predictions, bootstrap=0)
    return float(report["models"][0]["mae"]["mean"])


if __name__ == "__main__":
    print(mean_abs_yaw("fixtures/mini"), first_crop("fixtures/mini"))
