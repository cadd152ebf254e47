"""The PEP 517 backend of ``pip install .``: maturin's, after one check.

Without Rust, maturin's backend downloads a Rust toolchain (about 1 GB) into a
temporary folder and builds with it, without asking. This backend refuses at once
instead, saying how to install Rust (docs/python.md, "Install"): a toolchain is the
user's choice. Everything else is maturin's, unchanged.
"""

from __future__ import annotations

import os
import shutil
from typing import Any, List, Mapping, Optional

import maturin

_HOW = (
    "bengal-hp: building the Python package needs Rust (cargo) on PATH, and none was "
    "found. Install it from https://rustup.rs (one command: curl --proto '=https' "
    "--tlsv1.2 -sSf https://sh.rustup.rs | sh), open a new shell, then run pip install "
    "again. (The build does not download a toolchain by itself.)"
)


def _need_cargo() -> None:
    # maturin's own switch for its download, in case anything below looks.
    os.environ["MATURIN_NO_INSTALL_RUST"] = "1"
    if not (os.environ.get("CARGO") or shutil.which("cargo")):
        raise RuntimeError(_HOW)


def get_requires_for_build_wheel(config_settings: Optional[Mapping[str, Any]] = None) -> List[str]:
    _need_cargo()
    return maturin.get_requires_for_build_wheel(config_settings)


def get_requires_for_build_editable(config_settings: Optional[Mapping[str, Any]] = None) -> List[str]:
    _need_cargo()
    f = getattr(maturin, "get_requires_for_build_editable", maturin.get_requires_for_build_wheel)
    return f(config_settings)


def get_requires_for_build_sdist(config_settings: Optional[Mapping[str, Any]] = None) -> List[str]:
    os.environ["MATURIN_NO_INSTALL_RUST"] = "1"
    return maturin.get_requires_for_build_sdist(config_settings)


def prepare_metadata_for_build_wheel(metadata_directory: str,
                                     config_settings: Optional[Mapping[str, Any]] = None) -> str:
    _need_cargo()
    return maturin.prepare_metadata_for_build_wheel(metadata_directory, config_settings)


def prepare_metadata_for_build_editable(metadata_directory: str,
                                        config_settings: Optional[Mapping[str, Any]] = None) -> str:
    _need_cargo()
    f = getattr(maturin, "prepare_metadata_for_build_editable",
                maturin.prepare_metadata_for_build_wheel)
    return f(metadata_directory, config_settings)


def build_wheel(wheel_directory: str, config_settings: Optional[Mapping[str, Any]] = None,
                metadata_directory: Optional[str] = None) -> str:
    _need_cargo()
    return maturin.build_wheel(wheel_directory, config_settings, metadata_directory)


def build_editable(wheel_directory: str, config_settings: Optional[Mapping[str, Any]] = None,
                   metadata_directory: Optional[str] = None) -> str:
    _need_cargo()
    return maturin.build_editable(wheel_directory, config_settings, metadata_directory)


def build_sdist(sdist_directory: str, config_settings: Optional[Mapping[str, Any]] = None) -> str:
    os.environ["MATURIN_NO_INSTALL_RUST"] = "1"
    return maturin.build_sdist(sdist_directory, config_settings)
