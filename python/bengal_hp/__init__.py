"""bengal_hp: the Bengal-HP_RU head pose release in Python, read by the Rust library
``bengal-hp`` with the same guarantees as its CLI (schema detection, CSV dialects,
plausibility checks, resource bounds). See docs/python.md.

    >>> import bengal_hp
    >>> rel = bengal_hp.open("Bengal-HP_RU.zip")
    >>> rel.verify().ok
    >>> rel.labels("train")            # DataFrame (pandas) or dict of arrays
    >>> ds = bengal_hp.HeadPoseDataset("Bengal-HP_RU.zip", "train", crop="loose", size=224)
    >>> bengal_hp.evaluate(rel, "fixtures/eval/mini_model.csv")["models"][0]["mae"]
"""

from . import errors
from ._eval import evaluate
from ._native import __version__
from ._release import SPLITS, TABLE_COLUMNS, Release, Report, open
from .dataset import BIN_EDGES, CROP_MARGINS, HeadPoseDataset, bins_of
from .errors import *  # noqa: F401,F403

__all__ = [
    "open",
    "Release",
    "Report",
    "evaluate",
    "HeadPoseDataset",
    "bins_of",
    "BIN_EDGES",
    "CROP_MARGINS",
    "SPLITS",
    "TABLE_COLUMNS",
    "errors",
    "__version__",
]
__all__ += errors.__all__
