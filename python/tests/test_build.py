"""The build backend refuses at once without Rust, instead of downloading a toolchain."""

from __future__ import annotations

import importlib.util
import os

import pytest

from conftest import ROOT


def test_without_cargo_the_build_says_how_to_install_rust(monkeypatch, tmp_path):
    pytest.importorskip("maturin")
    spec = importlib.util.spec_from_file_location(
        "bengal_hp_build", ROOT / "python" / "build_backend" / "bengal_hp_build.py")
    backend = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(backend)
    monkeypatch.setenv("PATH", str(tmp_path))  # no cargo here
    monkeypatch.delenv("CARGO", raising=False)
    for call in (lambda: backend.get_requires_for_build_wheel(),
                 lambda: backend.build_wheel(str(tmp_path))):
        with pytest.raises(RuntimeError, match="rustup.rs"):
            call()
    assert os.environ["MATURIN_NO_INSTALL_RUST"] == "1"
