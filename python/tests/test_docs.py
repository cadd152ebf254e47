"""The Python blocks of docs/python.md run as written from the repository root (the
PyTorch block only when torch is installed)."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from conftest import ROOT

BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "python.md").read_text(), re.S)


def test_the_page_has_its_blocks():
    assert len(BLOCKS) >= 6
    assert sum("import torch" in b for b in BLOCKS) == 1


def test_the_walk_through_runs():
    code = "\n".join(b for b in BLOCKS if "import torch" not in b)
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == "True 17"
    assert "16" in lines
    assert "max_entry_bytes" in lines and "max_entry_bytes=..." in lines


def test_the_training_loop_runs():
    pytest.importorskip("torch")
    code = next(b for b in BLOCKS if "import torch" in b)
    env = dict(os.environ)
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                         env=env, timeout=600)
    assert out.returncode == 0, out.stderr


def test_mypy_is_clean_on_the_docs_blocks_and_a_typed_example(tmp_path):
    """The package is typed (py.typed, _native.pyi): mypy checks the docs' blocks as a
    user's script and python/examples/typed_example.py in strict mode."""
    pytest.importorskip("mypy")
    blocks = tmp_path / "docs_blocks.py"
    blocks.write_text("\n".join(b for b in BLOCKS if "import torch" not in b))
    for args in ([str(blocks)], ["--strict", str(ROOT / "python" / "examples" / "typed_example.py")]):
        out = subprocess.run([sys.executable, "-m", "mypy", "--no-incremental", *args],
                             cwd=tmp_path, capture_output=True, text=True)
        assert out.returncode == 0, out.stdout + out.stderr
