"""``bengal_hp.HeadPoseDataset``: a map-style dataset for PyTorch (or anything that
indexes), reading the release in place (folder or zip), decoding in Rust with the GIL
released. torch is not imported here: the items are NumPy arrays, which
``torch.utils.data.DataLoader``'s default collate turns into tensors."""

from __future__ import annotations

import random
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._release import SPLITS, PathLike, Release, _split
from .errors import InvalidError

#: The margin of each crop mode: ``"box"`` the face box itself, ``"loose"`` the box
#: grown by 0.6 of its size per side (``export --to fsanet-npz``'s default margin,
#: FSA-Net's own).
CROP_MARGINS = {"box": 0.0, "loose": 0.6}

#: ImageNet's per-channel mean and std (R, G, B), the ``output="float32"`` default:
#: what Hopenet's and 6DRepNet's loaders normalise with (``transforms.Normalize``).
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)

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
    """The head images of a split with their labels, in torchvision's shape.

    ``dataset[i]`` is ``(image, target)`` (``item="tuple"``, the default):

    - ``image``: H × W × 3 uint8 RGB (``output="uint8"``), or 3 × H × W float32
      (``output="float32"``): ``(v / 255 - mean) / std`` per channel, computed in
      Rust, equal to ``(img.astype(np.float32) / 255 - mean) / std`` with float32
      ``mean`` and ``std`` (``transforms.ToTensor()`` then ``Normalize(mean, std)``).
      ``mean`` and ``std`` default to ImageNet's (``IMAGENET_MEAN``, ``IMAGENET_STD``).
    - ``target`` by ``target``:

      - ``"euler"``: float64 (yaw, pitch, roll), degrees, as the release stores them;
      - ``"matrix"``: 3 × 3 float64, R = Rz(roll) · Ry(yaw) · Rx(pitch) (the
        library's, the convention ``eval`` scores in);
      - ``"bins"``: ``(bins, angles)``: int64 Hopenet bins (``bins_of``, always
        0 … 65) and the float64 angles.

    ``item="dict"`` gives a dict instead: ``image``, ``target``, ``pose`` (yaw,
    pitch, roll after the flip), ``landmarks`` (68 × 2) and ``bbox`` (x1, y1, x2, y2;
    NaN where none is stored) as stored, in the release image's pixels, before the
    crop, resize and flip; ``flipped``, ``name``, ``split``, ``uploader`` and
    ``index``.

    ``transform(image)``, ``target_transform(target)`` and ``transforms(image,
    target) -> (image, target)`` as in torchvision's ``VisionDataset``: give
    ``transforms`` (a joint transform, which sees both: an augmentation that flips
    or rotates the image must change the pose) or the other two, not both.

    ``split``: ``"train"``, ``"test"`` or ``"all"`` (both, train first).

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

    A batch (``dataset[a:b]``, ``__getitems__``) is decoded at once within the
    release's decode budget (``max_decode_bytes``, 128 MiB by default): a batch whose
    pixels come to more raises ``LimitError`` before decoding. Ctrl-C stops it.

    ``select(split=, uploaders=, max_abs_yaw=)`` gives the subset as a new dataset.
    Picklable: a DataLoader worker gets the labels and reopens its own reader.
    """

    def __init__(self, path: Union[PathLike, Release], split: str, crop: Union[str, float, None] = "box",
                 size: Optional[int] = None, transform: Optional[Callable[[Any], Any]] = None,
                 target: str = "euler", flip: Union[bool, float] = False,
                 max_abs_angle: Union[float, None, str] = "default",
                 target_transform: Optional[Callable[[Any], Any]] = None,
                 transforms: Optional[Callable[[Any, Any], Tuple[Any, Any]]] = None,
                 item: str = "tuple", output: str = "uint8",
                 mean: Optional[Sequence[float]] = None, std: Optional[Sequence[float]] = None,
                 **overrides: Any):
        rel = path if isinstance(path, Release) else Release(path, **overrides)
        self.path = rel.path
        self.overrides = rel.overrides
        if split == "all":
            self.split = "all"
        else:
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
        if transforms is not None and (transform is not None or target_transform is not None):
            raise InvalidError("give transforms (image and target together) or "
                               "transform / target_transform, not both (as torchvision)")
        for name, f in (("transform", transform), ("target_transform", target_transform),
                        ("transforms", transforms)):
            if f is not None and not callable(f):
                raise TypeError(f"{name} must be callable, not {type(f).__name__}")
        self.transform = transform
        self.target_transform = target_transform
        self.transforms = transforms
        if item not in ("tuple", "dict"):
            raise InvalidError(f"item {item!r}: expected 'tuple' or 'dict'")
        self.item = item
        if output not in ("uint8", "float32"):
            raise InvalidError(f"output {output!r}: expected 'uint8' or 'float32'")
        self.output = output
        if output == "uint8":
            if mean is not None or std is not None:
                raise InvalidError("mean and std are for output='float32'")
            self._norm: Optional[Tuple[List[float], List[float]]] = None
        else:
            m = [float(v) for v in (IMAGENET_MEAN if mean is None else mean)]
            d = [float(v) for v in (IMAGENET_STD if std is None else std)]
            if len(m) != 3 or len(d) != 3:
                raise InvalidError(f"mean {m!r}, std {d!r}: expected three values each (R, G, B)")
            if not all(np.isfinite(m)) or not all(np.isfinite(d) & (np.array(d) > 0)):
                raise InvalidError(f"mean {m!r}, std {d!r}: expected finite values, std above 0")
            self._norm = (m, d)
        self.mean = None if self._norm is None else tuple(self._norm[0])
        self.std = None if self._norm is None else tuple(self._norm[1])
        splits = SPLITS if self.split == "all" else (self.split,)
        names: List[str] = []
        item_splits: List[str] = []
        uploaders: List[Optional[str]] = []
        poses, boxes, marks = [], [], []
        for sp in splits:
            cols = rel._native.labels(sp)
            names += list(cols["name"])
            item_splits += [sp] * len(cols["name"])
            uploaders += list(cols["uploader"])
            poses.append(cols["pose"])
            boxes.append(cols["bbox"])
            marks.append(cols["landmarks"])
        pose_all = np.concatenate(poses)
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
            keep = keep[np.all(np.abs(pose_all) <= max_abs_angle, axis=1)]
        self.dropped = len(names) - len(keep)
        self._take(keep, names, item_splits, uploaders, pose_all,
                   np.concatenate(boxes), np.concatenate(marks))
        if self.margin is not None and len(self.boxes) and np.isnan(self.boxes).any():
            from .errors import SchemaError

            raise SchemaError(
                f"{rel.location}: crop={crop!r} needs a face box and the release stores none "
                "(name its key with bbox_key=)", hint="bbox_key", setting='bbox_key="KEY"')
        self._rel: Optional[Release] = rel

    def _take(self, keep, names, splits, uploaders, poses, boxes, landmarks) -> None:
        self.names = [names[i] for i in keep]
        self.splits = [splits[i] for i in keep]
        self.uploaders = [uploaders[i] for i in keep]
        self.poses = np.ascontiguousarray(poses[keep])
        self.boxes = np.ascontiguousarray(boxes[keep])
        self.landmarks = np.ascontiguousarray(landmarks[keep])

    def __len__(self) -> int:
        return len(self.names)

    def __repr__(self) -> str:
        bound = "" if self.max_abs_angle is None else f", max_abs_angle={self.max_abs_angle:g}"
        out = "" if self.output == "uint8" else f", output={self.output!r}"
        return (f"HeadPoseDataset({str(self.path)!r}, {self.split!r}, crop={self.crop!r}, "
                f"size={self.size}, target={self.target!r}{bound}{out}): {len(self)} heads"
                + (f", {self.dropped} left out" if self.dropped else ""))

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_rel"] = None  # each worker opens its own reader
        return state

    def _release(self) -> Release:
        if self._rel is None:
            self._rel = Release(self.path, **self.overrides)
        return self._rel

    def _box(self, i: int):
        return None if self.margin is None else tuple(float(v) for v in self.boxes[i])

    def _pixels(self) -> Dict[str, Any]:
        return {} if self._norm is None else {"mean": self._norm[0], "std": self._norm[1]}

    def image(self, i: int, flip: bool = False) -> np.ndarray:
        """Image ``i`` as cropped, resized (mirrored when ``flip``) and laid out by
        ``output``, before ``transform``."""
        i = self._index(i)
        return self._release()._native.crop(self.splits[i], self.names[i], self._box(i), self.margin,
                                            self.size, bool(flip), **self._pixels())

    def _index(self, i: Any) -> int:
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

    def __getitems__(self, indices: Iterable[int]):
        """A batch of items, its images decoded in parallel in Rust (the library's
        thread pool, GIL released, within the decode budget). ``DataLoader`` (torch ≥
        2.1) calls this with a batch's indices when the dataset has it; the items
        equal ``dataset[i]``'s."""
        if isinstance(indices, (str, bytes)) or not hasattr(indices, "__iter__"):
            raise TypeError(f"__getitems__ takes a sequence of integer indices, not "
                            f"{type(indices).__name__}")
        idx = [self._index(i) for i in indices]
        flips = [self._flip() for _ in idx]
        imgs: List[Any] = [None] * len(idx)
        native = self._release()._native
        for sp in dict.fromkeys(self.splits[i] for i in idx):
            at = [k for k, i in enumerate(idx) if self.splits[i] == sp]
            got = native.crops(sp, [self.names[idx[k]] for k in at], [self._box(idx[k]) for k in at],
                               self.margin, self.size, [flips[k] for k in at], **self._pixels())
            for k, img in zip(at, got):
                imgs[k] = img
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
        if self.transforms is not None:
            img, target = self.transforms(img, target)
        else:
            if self.transform is not None:
                img = self.transform(img)
            if self.target_transform is not None:
                target = self.target_transform(target)
        if self.item == "tuple":
            return img, target
        return {
            "image": img,
            "target": target,
            "pose": np.array([yaw, pitch, roll]),
            "landmarks": self.landmarks[i].copy(),
            "bbox": self.boxes[i].copy(),
            "flipped": flip,
            "name": self.names[i],
            "split": self.splits[i],
            "uploader": self.uploaders[i],
            "index": i,
        }

    def select(self, split: Optional[str] = None, uploaders: Optional[Iterable[str]] = None,
               max_abs_yaw: Optional[float] = None) -> "HeadPoseDataset":
        """The heads of this dataset that are of ``split``, by one of ``uploaders``
        (the metadata's uploader names) and within ``max_abs_yaw`` degrees of yaw
        (each ``None``: no condition), as a new dataset with the same settings, in
        the same order. ``dropped`` keeps counting the heads ``max_abs_angle`` left
        out."""
        mask = np.ones(len(self), dtype=bool)
        if split is not None:
            if split not in SPLITS:
                raise InvalidError(f"split {split!r}: expected 'train' or 'test'")
            mask &= np.array([s == split for s in self.splits], dtype=bool)
        if uploaders is not None:
            if isinstance(uploaders, str):
                uploaders = [uploaders]
            wanted = set(uploaders)
            mask &= np.array([u in wanted for u in self.uploaders], dtype=bool)
        if max_abs_yaw is not None:
            bound = float(max_abs_yaw)
            if not bound >= 0.0:
                raise InvalidError(f"max_abs_yaw {max_abs_yaw!r}: expected degrees, 0 or more")
            mask &= np.abs(self.poses[:, 0]) <= bound
        keep = np.flatnonzero(mask)
        out = HeadPoseDataset.__new__(HeadPoseDataset)
        out.__dict__.update(self.__dict__)
        out._take(keep, self.names, self.splits, self.uploaders, self.poses, self.boxes,
                  self.landmarks)
        return out
