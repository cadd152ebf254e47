"""labels / landmarks / poses / image against NumPy's own np.load of the npz files and
the CLI's `export --to table`."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

import bengal_hp
from conftest import MINI, MINI_RELEASE


def npz_of(split: str, name: str):
    stem = name.rsplit(".", 1)[0]
    return np.load(MINI_RELEASE / split / f"npz_{split}" / f"{stem}.npz")


@pytest.mark.parametrize("split", ["train", "test"])
def test_arrays_are_the_npz_values(split):
    rel = bengal_hp.open(MINI)
    names = rel.images(split)
    on_disk = sorted(p.name for p in (MINI_RELEASE / split / f"images_{split}").iterdir())
    assert names == on_disk
    lm, pose, box = rel.landmarks(split), rel.poses(split), rel.boxes(split)
    assert lm.shape == (len(names), 68, 2) and lm.dtype == np.float64
    assert pose.shape == (len(names), 3) and pose.dtype == np.float64
    for i, name in enumerate(names):
        z = npz_of(split, name)
        np.testing.assert_array_equal(lm[i], z["landmarks_68"].astype(np.float64))
        assert list(pose[i]) == [float(z["yaw"]), float(z["pitch"]), float(z["roll"])]
        np.testing.assert_array_equal(box[i], z["bbox"].astype(np.float64))


def test_labels_dict_is_export_table(exports):
    rel = bengal_hp.open(MINI)
    d = rel.labels(as_frame=False)
    with open(exports["table"], newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(d["image"]) == 72
    for i, r in enumerate(rows):
        assert r["split"] == d["split"][i]
        assert r["image"] == d["image"][i]
        for k in ("yaw", "pitch", "roll"):
            assert float(r[k]) == d[k][i]
        for j, k in enumerate(("bbox_x1", "bbox_y1", "bbox_x2", "bbox_y2")):
            assert float(r[k]) == d["bbox"][i, j]
        for p in range(68):
            assert float(r[f"x{p}"]) == d["landmarks"][i, p, 0]
            assert float(r[f"y{p}"]) == d["landmarks"][i, p, 1]
        for k in ("source_file", "uploader", "license", "attribution"):
            assert (r[k] or None) == d[k][i]


def test_labels_frame_is_export_table(exports):
    pd = pytest.importorskip("pandas")
    frame = bengal_hp.open(MINI).labels()
    want = pd.read_csv(exports["table"], keep_default_na=False, na_values={
        c: [""] for c in bengal_hp.TABLE_COLUMNS if c not in ("split", "image")})
    assert list(frame.columns) == bengal_hp.TABLE_COLUMNS == list(want.columns)
    for c in frame.columns:
        if frame[c].dtype == object:
            assert [None if (isinstance(v, float) and math.isnan(v)) else v for v in want[c]] == [
                v for v in frame[c]], c
        else:
            np.testing.assert_array_equal(frame[c].to_numpy(), want[c].to_numpy(), err_msg=c)


def test_poses_are_fsanet_npz_pose(exports):
    rel = bengal_hp.open(MINI)
    for split in ("train", "test"):
        z = np.load(exports["loose64"] / f"{split}.npz")
        np.testing.assert_array_equal(rel.poses(split), z["pose"])


def test_arrays_own_their_buffers_without_copies():
    rel = bengal_hp.open(MINI)
    lm = rel.landmarks("test")
    # The memory is the Rust buffer the array was built in, handed over (not copied).
    assert lm.flags["C_CONTIGUOUS"] and not lm.flags["OWNDATA"] and lm.base is not None
    d = rel.labels("test", as_frame=False)
    # yaw, pitch and roll are views of the one N × 3 block.
    assert d["yaw"].base is d["pitch"].base is d["roll"].base is not None


def test_image_is_the_jpeg_decoded():
    rel = bengal_hp.open(MINI)
    name = rel.images("test")[0]
    img = rel.image(name)
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    path = MINI_RELEASE / "test" / "images_test" / name
    try:
        from PIL import Image
    except ImportError:
        # The JPEG's frame header (SOF0/SOF2) names the size.
        data = path.read_bytes()
        i = 2
        while i < len(data):
            marker, length = data[i + 1], int.from_bytes(data[i + 2:i + 4], "big")
            if marker in (0xC0, 0xC1, 0xC2):
                h, w = int.from_bytes(data[i + 5:i + 7], "big"), int.from_bytes(data[i + 7:i + 9], "big")
                break
            i += 2 + length
        assert img.shape[:2] == (h, w)
        return
    want = np.asarray(Image.open(path).convert("RGB"))
    assert img.shape == want.shape
    # Two JPEG decoders (zune-jpeg, libjpeg-turbo): the same picture within a few levels.
    diff = np.abs(img.astype(int) - want.astype(int))
    assert diff.mean() < 1.5 and np.percentile(diff, 99) <= 8, (diff.mean(), diff.max())
    with pytest.raises(bengal_hp.InvalidError):
        rel.image("no-such-image.jpg")
