"""The exceptions of ``bengal_hp``: one base class, one subclass per kind of problem.

Every error the Rust library returns is raised as one of these, with the library's
message (it names the file, the value and the setting that fixes it) and, when the
library has advice, the typed hint:

- ``hint``: the name of the keyword argument that gets past it, e.g. ``"angle_unit"``,
  ``"max_entry_bytes"``, ``"landmarks_key"``, ``"allow_missing"``;
- ``setting``: that argument with its value, e.g. ``'angle_unit="rad"'``.

Both are ``None`` when there is no advice. A panic in the Rust code is raised as
``BengalHpError`` (naming it a bug), never as a crash of the interpreter.
"""

from __future__ import annotations

from typing import Optional


class BengalHpError(Exception):
    """Base class of every error ``bengal_hp`` raises."""

    def __init__(self, message: str, hint: Optional[str] = None, setting: Optional[str] = None):
        super().__init__(message)
        self.message = message
        self.hint = hint
        self.setting = setting

    def __reduce__(self):  # picklable across DataLoader workers
        return (type(self), (self.message, self.hint, self.setting))


class ReadError(BengalHpError, OSError):
    """A file or folder could not be read (the operating system's error)."""


class NotAReleaseError(BengalHpError):
    """The path does not hold a Bengal-HP_RU release."""


class ZipError(BengalHpError):
    """A zip archive that cannot be read."""


class AnnotationError(BengalHpError):
    """An annotation (``.npz``) file that cannot be read, or lacks a label."""


class SchemaError(AnnotationError):
    """The annotation keys could not be detected: name them (``landmarks_key=`` …)."""


class UnitError(BengalHpError, ValueError):
    """The values look stored in another unit or layout (``angle_unit``,
    ``landmark_units``, ``bbox_format``, ``angle_order``; ``radians`` for predictions)."""


class LimitError(BengalHpError):
    """A resource bound was reached (``max_entry_bytes=`` … raises it)."""


class MetadataError(BengalHpError):
    """A metadata CSV that cannot be parsed, or lacks a column."""


class ColumnError(MetadataError):
    """A metadata column could not be found: name it (``columns={"uploader": ...}``)."""


class ImageError(BengalHpError):
    """An image that cannot be read or decoded."""


class PredictionsError(BengalHpError, ValueError):
    """Bad predictions (or labels) given to ``evaluate``."""


class OutputError(BengalHpError):
    """An output that cannot be written."""


class PnpError(BengalHpError):
    """The PnP pipeline could not run on the points given."""


class InvalidError(BengalHpError, ValueError):
    """Bad options or arguments."""


__all__ = [
    "BengalHpError",
    "ReadError",
    "NotAReleaseError",
    "ZipError",
    "AnnotationError",
    "SchemaError",
    "UnitError",
    "LimitError",
    "MetadataError",
    "ColumnError",
    "ImageError",
    "PredictionsError",
    "OutputError",
    "PnpError",
    "InvalidError",
]
