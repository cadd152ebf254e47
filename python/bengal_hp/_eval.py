"""``bengal_hp.evaluate``: ``bengal-hp eval`` on Python objects."""

from __future__ import annotations

import io
import json
import os
import warnings
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from . import _native
from ._release import Release, Report
from .errors import InvalidError


def _is_frame(x: Any) -> bool:
    return type(x).__module__.startswith("pandas") and hasattr(x, "to_csv")


def _csv_of_columns(cols: Mapping[str, Any]) -> bytes:
    """A column mapping (``{"image": [...], "yaw": [...], ...}``) as CSV text, numbers
    written with ``repr`` (the shortest text that reads back to the same float)."""
    names = [str(k) for k in cols]
    values = [np.asarray(v).ravel() if not isinstance(v, (list, tuple)) else list(v) for v in cols.values()]
    n = {len(v) for v in values}
    if len(n) > 1:
        raise InvalidError(f"predictions: the columns have different lengths {sorted(n)}")
    buf = io.StringIO()
    import csv

    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for row in zip(*values):
        w.writerow([_cell(x) for x in row])
    return buf.getvalue().encode("utf-8")


def _cell(x: Any) -> str:
    if isinstance(x, (float, np.floating)):
        return repr(float(x))
    if isinstance(x, (np.integer,)):
        return str(int(x))
    if x is None:
        return ""
    return str(x)


def _by_image(m: Mapping[str, Any]) -> bytes:
    """``{image: (yaw, pitch, roll)}`` as CSV."""
    rows = []
    for image, v in m.items():
        a = np.asarray(v, dtype=float).ravel()
        if a.shape != (3,):
            raise InvalidError(
                f"predictions[{image!r}]: expected (yaw, pitch, roll), got {a.shape[0]} values"
            )
        rows.append((image, a))
    return _csv_of_columns({
        "image": [r[0] for r in rows],
        "yaw": [float(r[1][0]) for r in rows],
        "pitch": [float(r[1][1]) for r in rows],
        "roll": [float(r[1][2]) for r in rows],
    })


def _model_arg(name: Optional[str], preds: Any, what: str) -> Tuple[str, Optional[str], Optional[bytes], str]:
    """(name, path, csv bytes, name shown in errors)."""
    if isinstance(preds, (str, os.PathLike)):
        path = os.fspath(preds)
        return (name or _native.default_model_names([path])[0], path, None, path)
    shown = f"<{name or what}>"
    if _is_frame(preds):
        frame = preds
        if "image" not in frame.columns and frame.index.name is not None:
            frame = frame.reset_index()
        cols = {str(c): frame[c].to_numpy() for c in frame.columns}
        return (name or what, None, _csv_of_columns(cols), shown)
    if isinstance(preds, Mapping):
        values = list(preds.values())
        if values and all(np.ndim(v) == 1 and len(np.asarray(v)) == 3 for v in values) and not any(
            str(k).lower() in ("yaw", "pitch", "roll") for k in preds
        ):
            return (name or what, None, _by_image(preds), shown)
        return (name or what, None, _csv_of_columns(preds), shown)
    raise InvalidError(
        f"{what}: expected a path, a DataFrame, a dict of columns or a dict image → "
        f"(yaw, pitch, roll); got {type(preds).__name__}"
    )


def evaluate(rel_or_labels: Any, predictions: Any, **options: Any) -> Report:
    """Scores predictions as ``bengal-hp eval`` does: the same metrics, refusals and
    JSON (as a dict; ``.json`` the text).

    ``rel_or_labels``: a ``Release`` (``bengal_hp.open``) or a path to one — its
    labels — or, like ``eval --labels``, a labels table (a CSV path, DataFrame or
    dict of columns image, yaw, pitch, roll).

    ``predictions``: one model's predictions — a CSV path, a DataFrame, a dict of
    columns (``{"image": [...], "yaw": [...], "pitch": [...], "roll": [...]}``, or
    matrix / quaternion columns) or a dict ``{image: (yaw, pitch, roll)}`` — or
    several models as a list of ``(name, predictions)`` pairs.

    ``options``: ``eval``'s flags in snake case: ``split`` (``"test"``, ``"train"``,
    ``"all"``), ``radians``, ``degrees``, ``negate`` (``["pitch"]``), ``pred_columns``
    (``{"yaw": "Y"}``), ``input``, ``allow_missing``, ``wrap`` (``"360"``,
    ``"6drepnet"``), ``vectors``, ``max_abs_angle``, ``bootstrap``, ``seed``,
    ``cluster``, ``thresholds``; ``name`` names a single model. A repository's
    convention (docs/conventions.md): ``frame`` (a preset: ``"6drepnet"``,
    ``"3ddfa"``, ``"openface"``, …), or ``convention``, a TOML/JSON file path or a dict
    of the convention's fields (``{"sequence": "XYZ", "angles": ["pitch", "yaw",
    "roll"]}``); ``layout`` (``"rows"``, ``"columns"``) and ``quat_order``
    (``"wxyz"``, ``"xyzw"``) for matrices and quaternions; ``triple``
    (``"converted"``, ``"nearest"``). Without a convention, a file that fits the labels
    clearly better read another way raises ``PredictionsError`` naming the setting;
    with one named that fits clearly worse than another reading, the report is
    returned and a ``UserWarning`` names the better reading (``convention_checked=True``
    accepts the named one). The predictions
    (and a labels table) are read under the bounds ``max_entry_bytes``,
    ``max_csv_field`` and ``max_csv_rows``: by default the release's (those it
    was opened with), or the defaults for a labels table."""
    name = options.pop("name", None)
    unknown = sorted(set(options) - set(_native.EVAL_KEYS))
    if unknown:
        raise InvalidError(
            f"evaluate(): unknown option(s) {', '.join(unknown)}; the options are "
            + ", ".join(_native.EVAL_KEYS + ["name"])
        )
    if isinstance(predictions, list) and predictions and all(
        isinstance(p, tuple) and len(p) == 2 for p in predictions
    ):
        models = [_model_arg(str(n), p, "predictions") for n, p in predictions]
    else:
        models = [_model_arg(name, predictions, "predictions")]
    release = None
    labels = None
    if isinstance(rel_or_labels, Release):
        release = rel_or_labels
    elif isinstance(rel_or_labels, (str, os.PathLike)) and (
        os.path.isdir(rel_or_labels) or os.fspath(rel_or_labels).lower().endswith(".zip")
    ):
        release = Release(rel_or_labels)
    else:
        labels = _model_arg("labels", rel_or_labels, "labels")
    text = _native.evaluate(
        None if release is None else release._native, labels, models, json.dumps(options)
    )
    report = Report(text, True, "eval")
    for m in report.get("models", []):
        check = m.get("convention_check")
        if check and not check.get("accepted"):
            # The CLI's exit 1: scored as told, but another reading fits far better.
            report.ok = False
            warnings.warn(
                f"{m['name']}: read as {check['read_as']} (MAE {check['mae']:.2f}°), these "
                f"predictions fit the labels far better read as {check['better']} "
                f"(MAE {check['better_mae']:.2f}°); convention_checked=True keeps the "
                "named convention",
                UserWarning,
                stacklevel=2,
            )
    return report
