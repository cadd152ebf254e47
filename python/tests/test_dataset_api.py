"""HeadPoseDataset in torchvision's shape: transforms, dict items, select, float32 CHW
output normalised in Rust, the batch's decode budget, and Ctrl-C in long calls."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import bengal_hp
from conftest import MINI


def test_transform_target_transform_and_joint_transforms_as_torchvision():
    base = bengal_hp.HeadPoseDataset(MINI, "train", crop="box", size=16)
    img0, t0 = base[0]
    ds = bengal_hp.HeadPoseDataset(MINI, "train", crop="box", size=16,
                                   transform=lambda im: im[:, :, 0].copy(),
                                   target_transform=lambda t: t * 2)
    img, t = ds[0]
    assert img.shape == (16, 16) and np.array_equal(img, img0[:, :, 0])
    assert np.array_equal(t, t0 * 2)

    def joint(im, target):
        # An augmentation that mirrors the image must change the pose: it sees both.
        return im[:, ::-1].copy(), target * np.array([-1.0, 1.0, -1.0])

    ds = bengal_hp.HeadPoseDataset(MINI, "train", crop="box", size=16, transforms=joint)
    img, t = ds[0]
    flipped, tf = bengal_hp.HeadPoseDataset(MINI, "train", crop="box", size=16, flip=True)[0]
    assert np.array_equal(img, flipped)
    assert np.allclose(t, tf)
    with pytest.raises(bengal_hp.InvalidError, match="not both"):
        bengal_hp.HeadPoseDataset(MINI, "train", transforms=joint, transform=lambda x: x)
    with pytest.raises(TypeError, match="callable"):
        bengal_hp.HeadPoseDataset(MINI, "train", target_transform=3)


def test_dict_items_carry_the_labels_as_stored():
    rel = bengal_hp.open(MINI)
    cols = rel._native.labels("test")
    ds = bengal_hp.HeadPoseDataset(rel, "test", crop="loose", size=24, item="dict", flip=True)
    for i in range(len(ds)):
        d = ds[i]
        assert set(d) == {"image", "target", "pose", "landmarks", "bbox", "flipped", "name",
                          "split", "uploader", "index"}
        assert d["image"].shape == (24, 24, 3) and d["flipped"] is True
        yaw, pitch, roll = cols["pose"][i]
        assert d["pose"].tolist() == [-yaw, pitch, -roll] == d["target"].tolist()
        assert np.array_equal(d["landmarks"], cols["landmarks"][i])
        assert np.array_equal(d["bbox"], cols["bbox"][i])
        assert d["name"] == cols["name"][i] and d["split"] == "test"
        assert d["uploader"] == cols["uploader"][i] and d["index"] == i
    with pytest.raises(bengal_hp.InvalidError):
        bengal_hp.HeadPoseDataset(MINI, "test", item="list")


def test_select_by_split_uploader_and_yaw():
    both = bengal_hp.HeadPoseDataset(MINI, "all", crop=None, size=8)
    train = bengal_hp.HeadPoseDataset(MINI, "train", crop=None, size=8)
    test = bengal_hp.HeadPoseDataset(MINI, "test", crop=None, size=8)
    assert len(both) == len(train) + len(test)
    for part, ref in ((both.select(split="train"), train), (both.select(split="test"), test)):
        assert part.names == ref.names and np.array_equal(part.poses, ref.poses)
        for i in range(len(ref)):
            assert np.array_equal(part[i][0], ref[i][0])
    # A batch over both splits: each item read from its own split.
    batch = both[len(train) - 1:len(train) + 1]
    assert np.array_equal(batch[0][0], train[len(train) - 1][0])
    assert np.array_equal(batch[1][0], test[0][0])
    up = next(u for u in both.uploaders if u)
    by = both.select(uploaders=[up])
    assert len(by) == sum(u == up for u in both.uploaders) and set(by.uploaders) == {up}
    narrow = both.select(max_abs_yaw=20)
    want = np.abs(both.poses[:, 0]) <= 20
    assert len(narrow) == want.sum() and 0 < len(narrow) < len(both)
    assert both.select(split="test", max_abs_yaw=20).names == [
        n for n, s, y in zip(both.names, both.splits, both.poses[:, 0]) if s == "test" and abs(y) <= 20]
    with pytest.raises(bengal_hp.InvalidError):
        both.select(split="val")


@pytest.mark.parametrize("mean,std", [(None, None), ((0.5, 0.25, 0.0), (0.5, 0.5, 2.0))])
def test_float32_output_is_chw_normalised_exactly_as_numpy(mean, std):
    u8 = bengal_hp.HeadPoseDataset(MINI, "train", crop="loose", size=32, flip=True)
    f32 = bengal_hp.HeadPoseDataset(MINI, "train", crop="loose", size=32, flip=True,
                                    output="float32", mean=mean, std=std)
    m = np.array(bengal_hp.dataset.IMAGENET_MEAN if mean is None else mean, dtype=np.float32)
    s = np.array(bengal_hp.dataset.IMAGENET_STD if std is None else std, dtype=np.float32)
    batch = f32[0:len(f32)]
    for i in range(len(u8)):
        img = u8[i][0]
        want = ((img.astype(np.float32) / np.float32(255) - m) / s).transpose(2, 0, 1)
        got = f32[i][0]
        assert got.dtype == np.float32 and got.shape == (3, 32, 32)
        assert np.array_equal(got, want)
        assert np.array_equal(batch[i][0], want)
    with pytest.raises(bengal_hp.InvalidError):
        bengal_hp.HeadPoseDataset(MINI, "train", output="float32", std=(1, 0, 1))
    with pytest.raises(bengal_hp.InvalidError):
        bengal_hp.HeadPoseDataset(MINI, "train", mean=(0, 0, 0))


def test_a_batch_is_bounded_by_the_decode_budget():
    full = bengal_hp.HeadPoseDataset(MINI, "train", crop=None)
    sizes = [full.image(i).nbytes for i in range(len(full))]
    budget = sum(sizes[:3])
    ds = bengal_hp.HeadPoseDataset(MINI, "train", crop=None, max_decode_bytes=budget)
    # Within the budget: decoded; one image more: refused before decoding, naming it.
    assert [a.nbytes for a, _ in ds[0:3]] == sizes[:3]
    with pytest.raises(bengal_hp.LimitError) as e:
        ds.__getitems__([0, 1, 2, 3])
    assert e.value.hint == "max_decode_bytes"
    assert f"{sum(sizes[:4])} bytes" in str(e.value) and str(budget) in str(e.value)
    # Resized items are counted by their size: the same four fit.
    small = bengal_hp.HeadPoseDataset(MINI, "train", crop=None, size=8, max_decode_bytes=budget)
    assert len(small.__getitems__([0, 1, 2, 3])) == 4


CHILD = textwrap.dedent("""
    import signal, sys, time
    # Python's own Ctrl-C handler, whatever was inherited: a shell running CI in the
    # background starts its children with SIGINT ignored, and Python then keeps it so.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import bengal_hp
    mode = sys.argv[1]
    ds = bengal_hp.HeadPoseDataset(sys.argv[2], "train", crop=None, size=16)
    print("ready", flush=True)
    try:
        if mode == "batch":
            ds.__getitems__(list(range(len(ds))) * 500)
        else:
            while True:
                bengal_hp.HeadPoseDataset(sys.argv[2], "train", crop=None, size=16)
                bengal_hp.open(sys.argv[2]).labels()
        print("finished", flush=True)
    except KeyboardInterrupt:
        print("interrupted", repr(time.time()), flush=True)
    except BaseException as e:
        print("other", type(e).__name__, flush=True)
    # The release's reader still works after the interrupt.
    print("after", ds[0][0].shape, flush=True)
""")


def _interrupt(mode: str, delay: float):
    p = subprocess.Popen([sys.executable, "-c", CHILD, mode, str(MINI)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(delay)
    sent = time.time()
    p.send_signal(signal.SIGINT)
    try:
        out, err = p.communicate(timeout=60)
    finally:
        # A child that ignored the signal loops for ever: never left running.
        p.kill()
        p.wait()
    return out.split("\n"), err, sent


def test_ctrl_c_stops_a_long_batch_within_a_fifth_of_a_second():
    lines, err, sent = _interrupt("batch", 0.5)
    assert lines[0].startswith("interrupted"), (lines, err)
    assert float(lines[0].split()[1]) - sent < 0.2, (lines, sent)
    assert lines[1] == "after (16, 16, 3)", (lines, err)
    assert "PanicException" not in err and "panicked" not in err, err


@pytest.mark.parametrize("delay", [0.05, 0.2, 0.45])
def test_ctrl_c_while_labels_are_read_is_a_keyboard_interrupt_never_a_panic(delay):
    lines, err, _ = _interrupt("open", delay)
    assert lines[0].startswith("interrupted"), (lines, err)
    assert lines[1] == "after (16, 16, 3)", (lines, err)
    assert "PanicException" not in err and "panicked" not in err, err


def test_the_native_module_has_a_docstring():
    assert "bengal_hp" in (bengal_hp._native.__doc__ or "")
