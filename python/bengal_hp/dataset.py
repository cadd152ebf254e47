"""``bengal_hp.HeadPoseDataset``: a map-style dataset for PyTorch (or anything that
indexes), reading the release in place (folder or zip), decoding in Rust with the GIL
released. torch is not imported here: the items are NumPy arrays, which
``torch.utils.data.DataLoader``'s default collate turns into tensors."""

from __future__ import annotations

import random
from typing import Any, Callable, Optional, Union

import numpy as np

from . import _native
from ._release import PathLike, Release, _split
from .errors import InvalidError

#: The margin of each crop mode: ``"box"`` the face box itself, ``"loose"`` the box
#: grown by 0.6 of its size per side (``export --to fsanet-npz``'s default margin,
#: FSA-Net's own).
CROP_MARGINS = {"box": 0.0, "loose": 0.6}

#: Hopenet's bin edges: ``np.digitize(angle, BIN_EDGES) - 1`` gives 66 classes of 3°
#: over [-99°, 99°).
BIN_EDGES = np.array(range(-99, 102, 3))


def bins_of(angles: np.ndarray) -> np.ndarray:
    """Hopenet's bins of yaw, pitch, roll (degrees): ``np.digitize(x, range(-99, 102,
    3)) - 1``, always within 0 … 65 (Hopenet's 66-way classifier): an angle of exactly
    +99° is in the last bin, [96°, 99°] (``np.digitize`` alone gives it 66). An angle
    beyond ±99° has no bin and raises ``ValueError`` (``HeadPoseDataset`` leaves such
    heads out: ``max_abs_angle``)."""
    a = np.asarray(angles, dtype=np.float64)
    if np.any(~(np.abs(a) <= 99.0)):
        raise ValueError("an angle beyond ±99° (or not a number) has no Hopenet bin")
    return np.minimum(np.digitize(a, BIN_EDGES) - 1, 65)


class HeadPoseDataset:
    """The head images of one split with their labels.

    ``dataset[i]`` is ``(image, target)``: ``image`` H × W × 3 uint8 RGB (or what
    ``transform(image)`` returns); ``target`` by ``target``:

    - ``"euler"``: float64 (yaw, pitch, roll), degrees, as the release stores them;
    - ``"matrix"``: 3 × 3 float64, R = Rz(roll) · Ry(yaw) · Rx(pitch) (the library's,
      the convention ``eval`` scores in);
    - ``"bins"``: ``(bins, angles)``: int64 Hopenet bins (``bins_of``, always 0 … 65)
      and the float64 angles.

    ``max_abs_angle``: heads with an |angle| beyond it on any axis are left out, as
    6DRepNet's ``create_filename_list.py`` keeps |angle| ≤ 99° and ``export --to
    300w-lp`` leaves them out (``dropped`` counts them). Default: 99 for
    ``target="bins"`` (the bins end there; more is refused), ``None`` (every head)
    otherwise.

    ``crop``: ``"box"`` (the face box), ``"loose"`` (the box grown by 0.6 per side, the
    export's default margin), a float margin, or ``None`` (the whole image). ``size``:
    resize to size × size as ``export --to fsanet-npz`` does (OpenCV's INTER_LINEAR);
    ``crop`` + ``size`` give exactly the pixels that export writes with ``--margin``
    and ``--size``. ``flip``: mirror the image left to right and negate yaw and roll
    (the sign rule of docs/conventions.md, as Hopenet's loaders flip): ``True`` always,
    a float p with probability p (Python's ``random``, which DataLoader seeds per
    worker). ``overrides``: as ``bengal_hp.open``.

    Picklable: a DataLoader worker gets the labels and reopens its own reader.
    """

    def __init__(self, path: Union[PathLike, Release], split: str, crop: Union[str, float, None] = "box",
                 size: Optional[int] = None, transform: Optional[Callable[[np.ndarray], Any]] = None,
                 target: str = "euler", flip: Union[bool, float] = False,
                 max_abs_angle: Union[float, None, str] = "default", **overrides: Any):
        rel = path if isinstance(path, Release) else Release(path, **overrides)
        self.path = rel.path
        self.overrides = rel.overrides
        self.split = _split(split, False)
        if crop is None:
            self.margin = None
        elif isinstance(crop, str):
            if crop not in CROP_MARGINS:
                raise InvalidError(f"crop {crop!r}: expected 'box', 'loose', a margin or None")
            self.margin = CROP_MARGINS[crop]
        else:
            self.margin = float(crop)
        self.crop = crop
        self.size = None if size is None else int(size)
        if target not in ("euler", "matrix", "bins"):
            raise InvalidError(f"target {target!r}: expected 'euler', 'matrix' or 'bins'")
        self.target = target
        if isinstance(flip, bool):
            self.flip_p = 1.0 if flip else 0.0
        else:
            self.flip_p = float(flip)
            if not 0.0 <= self.flip_p <= 1.0:
                raise InvalidError(f"flip {flip!r}: expected True, False or a probability")
        self.transform = transform
        cols = rel._native.labels(self.split)
        names = list(cols["name"])
        poses = cols["pose"]
        boxes = cols["bbox"]
        keep = np.arange(len(names))
        if isinstance(max_abs_angle, str):
            if max_abs_angle != "default":
                raise InvalidError(f"max_abs_angle {max_abs_angle!r}: expected degrees or None")
            max_abs_angle = 99.0 if target == "bins" else None
        if max_abs_angle is not None:
            max_abs_angle = float(max_abs_angle)
            if not max_abs_angle > 0.0:
                raise InvalidError(f"max_abs_angle {max_abs_angle!r}: expected degrees above 0 or None")
        if target == "bins" and (max_abs_angle is None or max_abs_angle > 99.0):
            raise InvalidError(
                f"max_abs_angle {max_abs_angle!r}: target='bins' needs max_abs_angle <= 99 "
                "(Hopenet's bins end at ±99°)")
        self.max_abs_angle = max_abs_angle
        if max_abs_angle is not None:
            keep = keep[np.all(np.abs(poses) <= max_abs_angle, axis=1)]
        self.dropped = len(names) - len(keep)
        self.names = [names[i] for i in keep]
        self.poses = np.ascontiguousarray(poses[keep])
        self.boxes = np.ascontiguousarray(boxes[keep])
        if self.margin is not None and len(self.boxes) and np.isnan(self.boxes).any():
            from .errors import SchemaError

            raise SchemaError(
                f"{rel.location}: crop={crop!r} needs a face box and the release stores none "
                "(name its key with bbox_key=)", hint="bbox_key", setting='bbox_key="KEY"')
        self._rel: Optional[Release] = rel

    def __len__(self) -> int:
        return len(self.names)

    def __repr__(self) -> str:
        bound = "" if self.max_abs_angle is None else f", max_abs_angle={self.max_abs_angle:g}"
        return (f"HeadPoseDataset({str(self.path)!r}, {self.split!r}, crop={self.crop!r}, "
                f"size={self.size}, target={self.target!r}{bound}): {len(self)} heads"
                + (f", {self.dropped} left out" if self.dropped else ""))

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_rel"] = None  # each worker opens its own reader
        return state

    def _release(self) -> Release:
        if self._rel is None:
            self._rel = Release(self.path, **self.overrides)
        return self._rel

    def image(self, i: int, flip: bool = False) -> np.ndarray:
        """Image ``i`` as cropped and resized (mirrored when ``flip``), before ``transform``."""
        box = None if self.margin is None else tuple(float(v) for v in self.boxes[i])
        return self._release()._native.crop(self.split, self.names[i], box, self.margin,
                                            self.size, bool(flip))

    def _index(self, i: int) -> int:
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)):
            raise TypeError(
                f"HeadPoseDataset indices are integers, not {type(i).__name__} "
                f"({i!r}); a slice, ds[a:b], gives a list of items")
        if not -len(self) <= i < len(self):
            raise IndexError(f"index {i} out of range for {len(self)} images")
        return int(i) % len(self)

    def _flip(self) -> bool:
        return self.flip_p > 0.0 and (self.flip_p >= 1.0 or random.random() < self.flip_p)

    def __getitem__(self, i: Union[int, slice]):
        if isinstance(i, slice):
            # A list of items, decoded as one batch (``__getitems__``).
            return self.__getitems__(list(range(len(self)))[i])
        i = self._index(i)
        flip = self._flip()
        return self._item(i, self.image(i, flip), flip)

    def __getitems__(self, indices):
        """A batch of items, its images decoded in parallel in Rust (the library's
        thread pool, GIL released). ``DataLoader`` (torch ≥ 2.1) calls this with a
        batch's indices when the dataset has it; the items equal ``dataset[i]``'s."""
        idx = [self._index(i) for i in indices]
        flips = [self._flip() for _ in idx]
        boxes = [None if self.margin is None else tuple(float(v) for v in self.boxes[i])
                 for i in idx]
        imgs = self._release()._native.crops(self.split, [self.names[i] for i in idx], boxes,
                                             self.margin, self.size, flips)
        return [self._item(i, img, f) for i, img, f in zip(idx, imgs, flips)]

    def _item(self, i: int, img, flip: bool):
        yaw, pitch, roll = (float(v) for v in self.poses[i])
        if flip:
            yaw, roll = -yaw, -roll
        if self.target == "euler":
            target: Any = np.array([yaw, pitch, roll])
        elif self.target == "matrix":
            target = np.array(_native.euler_to_matrix(pitch, yaw, roll))
        else:
            angles = np.array([yaw, pitch, roll])
            target = (bins_of(angles).astype(np.int64), angles)
        if self.transform is not None:
            img = self.transform(img)
        return img, target

