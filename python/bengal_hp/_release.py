"""``bengal_hp.open`` and the ``Release`` it returns."""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Optional, Union

import numpy as np

from . import _native
from .errors import InvalidError

PathLike = Union[str, "os.PathLike[str]"]

#: The split names.
SPLITS = ("train", "test")


class Report(dict):
    """A report: the dict the CLI's ``--format json`` prints (``json.loads`` of it),
    with ``ok`` (what the CLI's exit code 0 means for the command), ``findings``
    (what went wrong or looks wrong) and ``json`` (the text itself)."""

    def __init__(self, text: str, ok: bool, command: str):
        super().__init__(json.loads(text))
        self.ok = bool(ok)
        self.json = text
        self.command = command

    @property
    def findings(self) -> List[Dict[str, Any]]:
        """``verify``: the checks that did not pass (fail or warn) and its warnings;
        ``stats`` and ``rederive``: the plausibility warnings and the files that
        could not be read."""
        out: List[Dict[str, Any]] = []
        for c in self.get("checks", []):
            if c.get("status") in ("fail", "warn"):
                out.append(c)
        for w in self.get("warnings", []):
            out.append(w if isinstance(w, dict) else {"message": str(w)})
        missing = self.get("missing_data")
        if isinstance(missing, dict):
            for f in missing.get("files", []) or []:
                out.append(f if isinstance(f, dict) else {"message": str(f)})
        return out

    def __repr__(self) -> str:
        return f"<bengal_hp {self.command} report ok={self.ok} findings={len(self.findings)}>"


def _fspath(p: Optional[PathLike]) -> Optional[str]:
    return None if p is None else os.fspath(p)


def _split(split: Optional[str], allow_none: bool = True) -> Optional[str]:
    if split is None and allow_none:
        return None
    if split not in SPLITS:
        raise InvalidError(f"split {split!r}: expected 'train' or 'test'")
    return split


def _table_columns() -> List[str]:
    cols = ["split", "image", "yaw", "pitch", "roll", "bbox_x1", "bbox_y1", "bbox_x2", "bbox_y2"]
    for i in range(68):
        cols += [f"x{i}", f"y{i}"]
    return cols + ["source_file", "uploader", "license", "attribution"]


#: The columns of ``Release.labels`` as a DataFrame: those of ``export --to table``.
TABLE_COLUMNS = _table_columns()


class Release:
    """A copy of the release opened read-only (``bengal_hp.open``)."""

    def __init__(self, path: PathLike, **overrides: Any):
        self.path = os.fspath(path)
        self.overrides = dict(overrides)
        unknown = sorted(set(overrides) - set(_native.OPEN_KEYS))
        if unknown:
            raise InvalidError(
                f"open(): unknown option(s) {', '.join(unknown)}; the options are "
                + ", ".join(_native.OPEN_KEYS)
            )
        opts = {k: (_fspath(v) if k == "schema" else v) for k, v in overrides.items()}
        self._native = _native.open(self.path, json.dumps(opts))

    # Picklable: the copy reopens the release (each DataLoader worker its own reader).
    def __reduce__(self):
        return (_reopen, (self.path, self.overrides))

    def __repr__(self) -> str:
        return f"bengal_hp.open({self.path!r})"

    @property
    def location(self) -> str:
        """Where the release was read from (the zip, or the folder)."""
        return self._native.location

    @property
    def is_zip(self) -> bool:
        return self._native.is_zip

    def images(self, split: str) -> List[str]:
        """The head image file names of ``split``, in name order (the rows of ``labels``)."""
        return self._native.images(_split(split, False))

    def __len__(self) -> int:
        return sum(self._native.count(s) for s in SPLITS)

    # Reports -------------------------------------------------------------------------
    def verify(self, deep: bool = False, expect: Optional[PathLike] = None,
               manifest: Optional[PathLike] = None) -> Report:
        """``bengal-hp verify``: the 17 checks; ``ok`` is False when one fails.
        ``expect`` a JSON profile (default: the paper's figures), ``manifest`` a
        manifest or sha256sum / md5sum file."""
        text, ok = self._native.verify(bool(deep), _fspath(expect), _fspath(manifest))
        return Report(text, ok, "verify")

    def stats(self, bin_width: float = 15.0) -> Report:
        """``bengal-hp stats``; ``ok`` is False when files could not be read or the
        labels look misread."""
        text, ok = self._native.stats(float(bin_width))
        return Report(text, ok, "stats")

    def rederive(self, points: str = "landmarks", fix: str = "mirror", solver: str = "faithful",
                 model: Optional[PathLike] = None, tolerance: float = 1.0, worst: int = 10,
                 convention: str = "paper") -> Report:
        """``bengal-hp rederive``: the Stage 1 PnP angles derived again and compared
        with the stored ones; ``ok`` as the CLI's exit code."""
        opts = dict(points=points, fix=fix, solver=solver, model=_fspath(model),
                    tolerance=tolerance, worst=worst, convention=convention)
        text, ok = self._native.rederive(json.dumps(opts))
        return Report(text, ok, "rederive")

    # Arrays --------------------------------------------------------------------------
    def _columns(self, split: Optional[str]) -> Dict[str, Any]:
        return self._native.labels(_split(split))

    def labels(self, split: Optional[str] = None, as_frame: Optional[bool] = None):
        """Every head image's labels (one split, or both), the values of
        ``export --to table``: a pandas DataFrame with its columns when pandas is
        installed (``as_frame=False`` forces the dict), else a dict of NumPy arrays:
        ``split``, ``image`` (path in the release), ``name`` (file name),
        ``source_file``, ``uploader``, ``license``, ``attribution`` (object arrays,
        ``None`` where no source row links), ``yaw``, ``pitch``, ``roll`` (degrees),
        ``bbox`` (N × 4: x1, y1, x2, y2, pixels; NaN where none is stored),
        ``landmarks`` (N × 68 × 2, pixels)."""
        c = self._columns(split)
        pose = c["pose"]
        out: Dict[str, Any] = {}
        for k in ("split", "image", "name"):
            out[k] = np.array(c[k], dtype=object)
        out["yaw"], out["pitch"], out["roll"] = pose[:, 0], pose[:, 1], pose[:, 2]
        out["bbox"] = c["bbox"]
        out["landmarks"] = c["landmarks"]
        for k in ("source_file", "uploader", "license", "attribution"):
            out[k] = np.array(c[k], dtype=object)
        if as_frame is False:
            return out
        try:
            import pandas as pd
        except ImportError:
            if as_frame:
                raise
            return out
        n = len(out["image"])
        data: Dict[str, Any] = {
            "split": out["split"], "image": out["image"],
            "yaw": out["yaw"], "pitch": out["pitch"], "roll": out["roll"],
        }
        for j, k in enumerate(("bbox_x1", "bbox_y1", "bbox_x2", "bbox_y2")):
            data[k] = out["bbox"][:, j]
        lm = out["landmarks"].reshape(n, 136)
        for i in range(68):
            data[f"x{i}"] = lm[:, 2 * i]
            data[f"y{i}"] = lm[:, 2 * i + 1]
        for k in ("source_file", "uploader", "license", "attribution"):
            data[k] = out[k]
        return pd.DataFrame(data, columns=TABLE_COLUMNS)

    def landmarks(self, split: str) -> np.ndarray:
        """The 68 landmarks of every head image of ``split``: N × 68 × 2 float64, pixels."""
        return self._columns(_split(split, False))["landmarks"]

    def poses(self, split: str) -> np.ndarray:
        """The stored pose of every head image of ``split``: N × 3 float64, degrees,
        columns yaw, pitch, roll (the order of ``export --to fsanet-npz``'s ``pose``)."""
        return self._columns(_split(split, False))["pose"]

    def boxes(self, split: str) -> np.ndarray:
        """The face boxes of ``split``: N × 4 float64 x1, y1, x2, y2 (NaN: none stored)."""
        return self._columns(_split(split, False))["bbox"]

    def image(self, name: str, split: Optional[str] = None) -> np.ndarray:
        """A head image decoded to RGB: H × W × 3 uint8 (``name`` a file name, or a
        path ending in one; ``split`` to look in one split only)."""
        return self._native.image(name, _split(split))


def _reopen(path: str, overrides: Dict[str, Any]) -> Release:
    return Release(path, **overrides)


def open(path: PathLike, **overrides: Any) -> Release:  # noqa: A001 (the package's verb)
    """Opens a release: its root folder, the folder holding it, or the ``.zip`` (read
    in place). ``overrides`` are the CLI's "Reading the release" flags in snake case:
    ``schema`` (a JSON file), ``landmarks_key``, ``mesh_key``, ``bbox_key``,
    ``bbox_format`` (``"xyxy"``/``"xywh"``), ``angles_key``, ``angle_order``
    (``"yaw,pitch,roll"``), ``pitch_key``, ``yaw_key``, ``roll_key``, ``angle_unit``
    (``"deg"``/``"rad"``), ``landmark_units`` (``"pixels"``/``"normalized"``),
    ``columns`` (``{"uploader": "Uploader"}``) and the limits ``max_entry_bytes``,
    ``max_image_pixels``, ``max_csv_field``, ``max_entries``, ``max_inner_zip_bytes``,
    ``max_zip_ratio``, ``max_csv_rows``, ``max_decode_bytes``."""
    return Release(path, **overrides)
