"""HeadPoseDataset: the pixels `export --to fsanet-npz` writes (np.load of its npz),
targets, flip, and pickling into worker processes."""

from __future__ import annotations

import math
import multiprocessing as mp
import pickle

import numpy as np
import pytest

import bengal_hp
from conftest import MINI


@pytest.mark.parametrize("split", ["train", "test"])
@pytest.mark.parametrize("crop,size,export", [("loose", 64, "loose64"), ("box", 32, "box32"),
                                              (0.3, 48, "m03_48")])
def test_crops_are_the_exports_pixels(exports, split, crop, size, export):
    z = np.load(exports[export] / f"{split}.npz")
    ds = bengal_hp.HeadPoseDataset(MINI, split, crop=crop, size=size)
    assert len(ds) == len(z["image"])
    for i in range(len(ds)):
        img, target = ds[i]
        assert img.shape == (size, size, 3) and img.dtype == np.uint8
        np.testing.assert_array_equal(img, z["image"][i])
        np.testing.assert_array_equal(target, z["pose"][i])


def test_a_crop_without_resize_is_the_box_rectangle():
    rel = bengal_hp.open(MINI)
    ds = bengal_hp.HeadPoseDataset(rel, "test", crop="loose")
    boxes = rel.boxes("test")
    for i, name in enumerate(rel.images("test")[:5]):
        full = rel.image(name)
        h, w = full.shape[:2]
        x1, y1, x2, y2 = boxes[i]
        bw, bh = x2 - x1, y2 - y1
        x0 = int(min(max(math.floor(x1 - 0.6 * bw), 0), w))
        xe = int(min(max(math.ceil(x2 + 0.6 * bw), 0), w))
        y0 = int(min(max(math.floor(y1 - 0.6 * bh), 0), h))
        ye = int(min(max(math.ceil(y2 + 0.6 * bh), 0), h))
        np.testing.assert_array_equal(ds.image(i), full[y0:ye, x0:xe])
    whole = bengal_hp.HeadPoseDataset(rel, "test", crop=None)
    np.testing.assert_array_equal(whole[0][0], rel.image(rel.images("test")[0]))


def test_flip_mirrors_and_negates_yaw_and_roll(exports):
    z = np.load(exports["loose64"] / "test.npz")
    ds = bengal_hp.HeadPoseDataset(MINI, "test", crop="loose", size=64, flip=True)
    for i in range(len(ds)):
        img, (yaw, pitch, roll) = ds[i]
        np.testing.assert_array_equal(img, z["image"][i][:, ::-1])
        y, p, r = z["pose"][i]
        assert (yaw, pitch, roll) == (-y, p, -r)


def test_bins_are_hopenets():
    rel = bengal_hp.open(MINI)
    pose = rel.poses("train")
    ds = bengal_hp.HeadPoseDataset(rel, "train", target="bins")
    keep = np.all(np.abs(pose) <= 99, axis=1)
    assert len(ds) == keep.sum() and ds.dropped == (~keep).sum()
    for i, (b, cont) in enumerate(ds[j][1] for j in range(len(ds))):
        want = pose[keep][i]
        np.testing.assert_array_equal(cont, want)
        np.testing.assert_array_equal(b, np.minimum(np.digitize(want, range(-99, 102, 3)) - 1, 65))
        assert b.min() >= 0 and b.max() <= 65


def test_bins_at_plus_and_minus_99_exactly_stay_within_0_to_65():
    # np.digitize alone puts +99.0 in class 66, past Hopenet's 66-way classifier.
    assert (np.digitize([99.0], range(-99, 102, 3)) - 1)[0] == 66
    b = bengal_hp.bins_of(np.array([-99.0, -98.9, 0.0, 95.9, 96.0, 98.99, 99.0]))
    assert b.tolist() == [0, 0, 33, 64, 65, 65, 65]
    with pytest.raises(ValueError):
        bengal_hp.bins_of(np.array([99.0001]))
    with pytest.raises(ValueError):
        bengal_hp.bins_of(np.array([float("nan")]))
    # target="bins" never goes past 99: a wider bound is refused.
    with pytest.raises(bengal_hp.InvalidError):
        bengal_hp.HeadPoseDataset(MINI, "train", target="bins", max_abs_angle=120)
    with pytest.raises(bengal_hp.InvalidError):
        bengal_hp.HeadPoseDataset(MINI, "train", target="bins", max_abs_angle=None)
    # max_abs_angle applies to every target, as export --to 300w-lp's bound does.
    pose = bengal_hp.open(MINI).poses("train")
    ds = bengal_hp.HeadPoseDataset(MINI, "train", max_abs_angle=30, crop=None, size=8)
    keep = np.all(np.abs(pose) <= 30, axis=1)
    assert len(ds) == keep.sum() and ds.dropped == (~keep).sum() and ds.dropped > 0


def test_matrix_target_is_rz_ry_rx():
    ds = bengal_hp.HeadPoseDataset(MINI, "test", target="matrix", crop=None, size=16)
    pose = bengal_hp.open(MINI).poses("test")

    def rot(axis, deg):
        c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        return {"x": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
                "y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
                "z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]

    for i in range(len(ds)):
        yaw, pitch, roll = pose[i]
        want = rot("z", roll) @ rot("y", yaw) @ rot("x", pitch)
        np.testing.assert_allclose(ds[i][1], want, atol=1e-12)


def _items(ds, idx):
    return [(i, ds[i][0].tobytes(), ds[i][1].tolist()) for i in idx]


def test_workers_read_the_same_items():
    """Each worker unpickles the dataset and opens its own reader (DataLoader with 2
    workers when torch is installed, the same protocol through multiprocessing)."""
    ds = bengal_hp.HeadPoseDataset(MINI, "train", crop="loose", size=32)
    want = {i: (ds[i][0], ds[i][1]) for i in range(len(ds))}
    state = pickle.loads(pickle.dumps(ds))
    assert state._rel is None and len(state) == len(ds)
    try:
        import torch  # noqa: F401
        from torch.utils.data import DataLoader
    except ImportError:
        ctx = mp.get_context("spawn")
        with ctx.Pool(2) as pool:
            chunks = pool.starmap(_items, [(ds, range(0, len(ds), 2)), (ds, range(1, len(ds), 2))])
        got = [x for c in chunks for x in c]
        assert sorted(i for i, _, _ in got) == list(range(len(ds)))
        for i, img, target in got:
            assert img == want[i][0].tobytes()
            assert target == want[i][1].tolist()
        return
    loader = DataLoader(ds, batch_size=8, num_workers=2, shuffle=False)
    n = 0
    for imgs, targets in loader:
        for k in range(imgs.shape[0]):
            np.testing.assert_array_equal(imgs[k].numpy(), want[n][0])
            np.testing.assert_array_equal(targets[k].numpy(), want[n][1])
            n += 1
    assert n == len(ds)


def test_torch_is_not_imported():
    import subprocess
    import sys

    code = ("import sys, bengal_hp; ds = bengal_hp.HeadPoseDataset(%r, 'test', size=16); ds[0]; "
            "print('torch' in sys.modules)") % str(MINI)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_a_batch_is_its_items(exports):
    """__getitems__ (parallel decoding) gives what __getitem__ gives, in order."""
    z = np.load(exports["loose64"] / "train.npz")
    ds = bengal_hp.HeadPoseDataset(MINI, "train", crop="loose", size=64)
    idx = [5, 0, 3, 3, -1, 17]
    batch = ds.__getitems__(idx)
    assert len(batch) == len(idx)
    for i, (img, target) in zip(idx, batch):
        np.testing.assert_array_equal(img, z["image"][i])
        np.testing.assert_array_equal(target, z["pose"][i])
    flipped = bengal_hp.HeadPoseDataset(MINI, "train", crop="loose", size=64, flip=True)
    for i, (img, (yaw, _, roll)) in zip(idx, flipped.__getitems__(idx)):
        np.testing.assert_array_equal(img, z["image"][i][:, ::-1])
        assert (yaw, roll) == (-z["pose"][i][0], -z["pose"][i][2])
    with pytest.raises(IndexError):
        ds.__getitems__([0, len(ds)])


def test_indexing_takes_integers_and_slices_and_refuses_the_rest_clearly():
    ds = bengal_hp.HeadPoseDataset(MINI, "test", crop=None, size=8)
    items = ds[0:3]
    assert isinstance(items, list) and len(items) == 3
    for k, (img, target) in enumerate(items):
        want_img, want_target = ds[k]
        np.testing.assert_array_equal(img, want_img)
        np.testing.assert_array_equal(target, want_target)
    assert len(ds[::5]) == len(range(0, len(ds), 5))
    np.testing.assert_array_equal(ds[np.int64(1)][1], ds[1][1])
    np.testing.assert_array_equal(ds[-1][1], ds[len(ds) - 1][1])
    for bad in ("x", 1.0, None, True):
        with pytest.raises(TypeError, match="indices are integers"):
            ds[bad]
    with pytest.raises(IndexError):
        ds[len(ds)]


def test_the_repr_shows_the_crop_and_the_counts():
    ds = bengal_hp.HeadPoseDataset(MINI, "train", crop="loose", size=64, target="bins")
    r = repr(ds)
    assert "crop='loose'" in r and "size=64" in r and "target='bins'" in r
    assert f"{len(ds)} heads" in r and "max_abs_angle=99" in r
