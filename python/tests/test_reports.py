"""verify / stats / rederive: the same reports as the CLI's --format json; errors as
the exception hierarchy with the typed hint."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import bengal_hp
from conftest import EXPECTED, MINI, MINI_RELEASE, cli_json


def test_verify_is_the_clis_json(mini):
    rel = bengal_hp.open(str(MINI))
    got = rel.verify(expect=EXPECTED)
    want = cli_json("verify", MINI, "--expect", EXPECTED)
    assert dict(got) == want
    assert got.ok is True and want["ok"] is True
    assert got.findings == []
    # 17 checks, as the CLI documents.
    assert len(got["checks"]) == 17


def test_verify_against_the_paper_fails_on_the_mini_release(mini):
    got = bengal_hp.open(MINI).verify()
    want = cli_json("verify", MINI, ok_codes=(1,))
    assert dict(got) == want
    assert got.ok is False
    failed = {c["id"] for c in got.findings if c["status"] == "fail"}
    assert "counts.head_images" in failed


def test_stats_is_the_clis_json(mini):
    got = bengal_hp.open(MINI).stats(bin_width=10)
    want = cli_json("stats", MINI, "--bin-width", "10")
    assert dict(got) == want
    assert got.ok


def test_rederive_is_the_clis_json(mini):
    got = bengal_hp.open(MINI).rederive(tolerance=0.5, worst=3)
    want = cli_json("rederive", MINI, "--tolerance", "0.5", "--worst", "3")
    assert dict(got) == want
    assert got.ok


def test_a_zip_reads_as_the_folder(mini_zip):
    z = bengal_hp.open(mini_zip)
    assert z.is_zip
    f = bengal_hp.open(MINI)
    a, b = z.labels("test", as_frame=False), f.labels("test", as_frame=False)
    for k in ("yaw", "pitch", "roll", "bbox", "landmarks"):
        np.testing.assert_array_equal(a[k], b[k])
    assert list(a["image"]) == list(b["image"])
    assert z.stats()["splits"] == f.stats()["splits"]


def test_no_release_is_a_typed_error(tmp_path):
    with pytest.raises(bengal_hp.ReadError):
        bengal_hp.open(tmp_path / "nothing-here")
    with pytest.raises(bengal_hp.NotAReleaseError) as e:
        bengal_hp.open(tmp_path)
    assert isinstance(e.value, bengal_hp.BengalHpError)


def test_a_limit_carries_its_hint():
    rel = bengal_hp.open(MINI, max_entry_bytes=1000)
    with pytest.raises(bengal_hp.LimitError) as e:
        rel.labels()
    assert e.value.hint == "max_entry_bytes"
    assert "max_entry_bytes=" in str(e.value)  # the advice names the keyword, not a flag
    assert "--max-entry-bytes" not in str(e.value)


def test_unknown_options_are_refused():
    with pytest.raises(bengal_hp.InvalidError, match="unknown option"):
        bengal_hp.open(MINI, landmark_key="x")
    with pytest.raises(bengal_hp.InvalidError):
        bengal_hp.open(MINI, angle_unit="furlongs")


@pytest.fixture(scope="module")
def radians_copy(tmp_path_factory) -> Path:
    """The mini release with every stored angle converted to radians (numpy)."""
    d = tmp_path_factory.mktemp("rad") / "Bengal-HP_RU"
    shutil.copytree(MINI_RELEASE, d)
    for f in d.glob("*/npz_*/*.npz"):
        z = dict(np.load(f))
        for k in ("pitch", "yaw", "roll"):
            z[k] = np.deg2rad(z[k])
        np.savez(f, **z)
    return d


def test_angles_in_radians_raise_a_unit_error_naming_the_fix(radians_copy):
    with pytest.raises(bengal_hp.UnitError) as e:
        bengal_hp.open(radians_copy).labels("test")
    assert e.value.hint == "angle_unit"
    assert e.value.setting == 'angle_unit="rad"'
    # With the fix, the labels are the original degrees.
    got = bengal_hp.open(radians_copy, angle_unit="rad").poses("test")
    want = bengal_hp.open(MINI).poses("test")
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    st = bengal_hp.open(radians_copy).stats()
    assert not st.ok
    assert any(f.get("id") == "angle_unit" for f in st.findings)
