"""Shared fixtures: the mini release, the CLI binary, exports made by the CLI."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MINI = ROOT / "fixtures" / "mini"
MINI_RELEASE = MINI / "Bengal-HP_RU"
EXPECTED = MINI / "expected.json"


def cli_binary() -> Path:
    """The bengal-hp CLI: $BENGAL_HP_BIN, else a built target/{release,debug}/bengal-hp."""
    env = os.environ.get("BENGAL_HP_BIN")
    if env:
        p = Path(env)
        if not p.is_file():
            raise RuntimeError(f"BENGAL_HP_BIN={env}: no such file")
        return p
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / "bengal-hp"
        if p.is_file():
            return p
    pytest.skip("no bengal-hp binary: run `cargo build` or set BENGAL_HP_BIN")


def run_cli(*args: str, ok_codes=(0,)) -> subprocess.CompletedProcess:
    p = subprocess.run([str(cli_binary()), *map(str, args)], capture_output=True, text=True)
    if p.returncode not in ok_codes:
        raise AssertionError(f"bengal-hp {' '.join(map(str, args))} exited {p.returncode}:\n{p.stderr}")
    return p


#: Advice is spelled for its reader: the CLI names a flag where the package names a
#: keyword argument (python/src/spell.rs). The CLI's spellings in the reports compared.
FLAG_TO_KEYWORD = {
    "verify --manifest FILE": 'verify(manifest=\\"FILE\\")',
    "--deep": "deep=True",
    "(--negate)": "(negate=[...])",
}


def cli_json(*args: str, ok_codes=(0,)) -> dict:
    """The CLI's --format json, its advice spelled as the package spells it."""
    text = run_cli(*args, "--format", "json", ok_codes=ok_codes).stdout
    for flag, keyword in FLAG_TO_KEYWORD.items():
        text = text.replace(flag, keyword)
    return json.loads(text)


@pytest.fixture(scope="session")
def mini() -> Path:
    return MINI


@pytest.fixture(scope="session")
def exports(tmp_path_factory) -> dict:
    """The mini release exported by the CLI: table, fsanet-npz at two margins and sizes
    (in RGB, `--channels rgb`, the order HeadPoseDataset yields; the export's default
    is FSA-Net's BGR)."""
    base = tmp_path_factory.mktemp("exports")
    out = {}
    run_cli("export", MINI, "--to", "table", "--out", base / "table", "--quiet")
    out["table"] = base / "table" / "labels.csv"
    for name, extra in {
        "loose64": ["--size", "64"],
        "box32": ["--size", "32", "--margin", "0"],
        "m03_48": ["--size", "48", "--margin", "0.3"],
    }.items():
        run_cli(
            "export", MINI, "--to", "fsanet-npz", "--channels", "rgb",
            "--out", base / name, *extra, "--quiet",
        )
        out[name] = base / name
    return out


@pytest.fixture(scope="session")
def mini_zip(tmp_path_factory) -> Path:
    """The mini release as a zip archive (Python's zipfile, deflated)."""
    d = tmp_path_factory.mktemp("zip")
    return Path(shutil.make_archive(str(d / "Bengal-HP_RU"), "zip", MINI, "Bengal-HP_RU"))
