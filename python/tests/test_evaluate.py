"""evaluate against the CLI's `eval --format json` on the same predictions."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import bengal_hp
from conftest import MINI, cli_json, run_cli


@pytest.fixture(scope="module")
def preds(tmp_path_factory):
    """Predictions for the mini test split: the labels plus seeded noise (numpy)."""
    rel = bengal_hp.open(MINI)
    d = rel.labels("test", as_frame=False)
    rng = np.random.default_rng(7)
    noise = rng.normal(0, 4, size=(len(d["name"]), 3))
    cols = {"image": list(d["name"]), "yaw": d["yaw"] + noise[:, 0],
            "pitch": d["pitch"] + noise[:, 1], "roll": d["roll"] + noise[:, 2]}
    path = tmp_path_factory.mktemp("preds") / "model_a.csv"
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["image", "yaw", "pitch", "roll"])
        for i in range(len(cols["image"])):
            w.writerow([cols["image"][i]] + [repr(float(cols[k][i])) for k in ("yaw", "pitch", "roll")])
    return path, cols


def test_a_path_scores_as_the_cli(preds):
    path, _ = preds
    want = cli_json("eval", MINI, path, "--bootstrap", "200", "--seed", "3")
    got = bengal_hp.evaluate(bengal_hp.open(MINI), path, bootstrap=200, seed=3)
    assert dict(got) == want
    assert want["models"][0]["name"] == "model_a"


def test_arrays_and_frames_score_as_the_file(preds):
    path, cols = preds
    want = cli_json("eval", MINI, path, "--bootstrap", "100", "--wrap", "360",
                    "--thresholds", "5,10,30", "--negate", "pitch")
    opts = dict(bootstrap=100, wrap="360", thresholds=[5, 10, 30], negate=["pitch"], name="model_a")
    got = bengal_hp.evaluate(MINI, cols, **opts)
    # The same numbers; only where the predictions came from differs.
    assert _without_paths(dict(got)) == _without_paths(want)
    by_image = {cols["image"][i]: (cols["yaw"][i], cols["pitch"][i], cols["roll"][i])
                for i in range(len(cols["image"]))}
    got2 = bengal_hp.evaluate(bengal_hp.open(MINI), by_image, **opts)
    assert _without_paths(dict(got2)) == _without_paths(want)
    try:
        import pandas as pd
    except ImportError:
        return
    got3 = bengal_hp.evaluate(bengal_hp.open(MINI), pd.DataFrame(cols), **opts)
    assert _without_paths(dict(got3)) == _without_paths(want)


def _without_paths(report):
    """The report without the predictions' file names (a path for the CLI, a
    placeholder for in-memory predictions)."""
    import json

    text = json.dumps(report, sort_keys=True)
    for m in report.get("models", []):
        if m.get("path"):
            text = text.replace(json.dumps(m["path"]), '"<predictions>"')
    return json.loads(text)


def test_labels_table_scores_as_eval_labels(preds, tmp_path):
    path, cols = preds
    rel = bengal_hp.open(MINI)
    d = rel.labels("test", as_frame=False)
    labels = tmp_path / "labels.csv"
    with open(labels, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["image", "yaw", "pitch", "roll"])
        for i in range(len(d["name"])):
            w.writerow([d["name"][i]] + [repr(float(d[k][i])) for k in ("yaw", "pitch", "roll")])
    want = cli_json("eval", "--labels", labels, path, "--bootstrap", "50")
    got = bengal_hp.evaluate(labels, path, bootstrap=50)
    assert dict(got) == want


def test_refusals_are_the_clis(preds, tmp_path):
    path, cols = preds
    short = {k: v[:-2] for k, v in cols.items()}
    with pytest.raises(bengal_hp.PredictionsError) as e:
        bengal_hp.evaluate(MINI, short)
    assert e.value.hint == "allow_missing"
    p = run_cli("eval", MINI, path, "--bootstrap", "0", ok_codes=(0,))
    assert p.returncode == 0
    rad = {k: (np.deg2rad(v) / 100 if k != "image" else v) for k, v in cols.items()}
    with pytest.raises(bengal_hp.BengalHpError) as e:
        bengal_hp.evaluate(MINI, rad)
    assert e.value.hint in ("radians", "degrees")
    ok = bengal_hp.evaluate(MINI, short, allow_missing=True, bootstrap=0)
    assert ok["models"][0]["n"] == len(short["image"]) or "missing" in str(ok)
    with pytest.raises(bengal_hp.InvalidError, match="unknown option"):
        bengal_hp.evaluate(MINI, path, allowmissing=True)


def test_predictions_are_read_under_the_reading_bounds(preds, tmp_path):
    # 50 rows against a row bound of 40, which the mini release's metadata
    # (32 and 10 rows) passes: the bound of the release the predictions are
    # scored on applies to them, as `eval --max-csv-rows` does.
    path, cols = preds
    many = tmp_path / "many.csv"
    with open(many, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["image", "yaw", "pitch", "roll"])
        for i in range(50):
            w.writerow([f"x{i}.jpg", 1.0, 2.0, 3.0])
    p = run_cli("eval", MINI, many, "--max-csv-rows", "40", ok_codes=(2,))
    assert "--max-csv-rows" in p.stderr and "many.csv" in p.stderr
    small = bengal_hp.open(MINI, max_csv_rows=40)
    with pytest.raises(bengal_hp.BengalHpError) as e:
        bengal_hp.evaluate(small, many, bootstrap=0)
    assert e.value.hint == "max_csv_rows"
    # The 16 test heads' predictions pass under it and score as without it.
    ok = bengal_hp.evaluate(small, path, bootstrap=0)
    assert ok["models"][0]["n"] == len(cols["image"]) == 16
    # evaluate's own bound over the release's.
    with pytest.raises(bengal_hp.BengalHpError) as e:
        bengal_hp.evaluate(bengal_hp.open(MINI), path, bootstrap=0, max_csv_rows=10)
    assert e.value.hint == "max_csv_rows"
    # In-memory predictions (a dict of columns) are bounded alike.
    with pytest.raises(bengal_hp.BengalHpError) as e:
        bengal_hp.evaluate(small, cols, bootstrap=0, max_csv_rows=10)
    assert e.value.hint == "max_csv_rows"
    # A labels table has no release: the default bound, or evaluate's.
    with pytest.raises(bengal_hp.BengalHpError) as e:
        bengal_hp.evaluate(many, path, bootstrap=0, max_csv_rows=40)
    assert e.value.hint == "max_csv_rows"
    assert str(e.value).startswith("the labels (read as image,yaw,pitch,roll): ")
    assert "max_csv_rows" in str(e.value) and "many.csv:42" in str(e.value)


CONV = MINI.parent / "eval" / "conventions"


def _conv_expected():
    import json

    return json.loads((CONV / "expected.json").read_text())


def test_presets_and_convention_dicts_give_the_repositories_numbers():
    """The same conventions as `eval --frame` / `--convention`, against the numbers
    fixtures/eval/conventions/make_conventions.py computed with NumPy/SciPy."""
    exp = _conv_expected()
    labels = CONV / "labels.csv"
    got = bengal_hp.evaluate(labels, CONV / "opal23_noisy.csv", frame="opal23", bootstrap=0,
                             convention_checked=True)
    assert got["models"][0]["mae"]["mean"] == pytest.approx(exp["opal23_noisy"]["mean"], abs=1e-6)
    assert got["models"][0]["pose_error"] == pytest.approx(exp["opal23_noisy"]["pose_error"], abs=1e-6)
    assert got["settings"]["inputs"][0]["convention"]["sequence"] == "XYZ"
    # VGGHeads written as a dict of the convention's fields, as a file would hold them.
    vgg = {"sequence": "xyz", "angles": ["pitch", "yaw", "roll"], "transpose": True,
           "offsets": {"pitch": 180}}
    got = bengal_hp.evaluate(labels, CONV / "vggheads_noisy.csv", convention=vgg, bootstrap=0)
    assert got.ok
    assert got["models"][0]["mae"]["mean"] == pytest.approx(exp["vggheads_noisy"]["mean"], abs=1e-6)
    # OpenFace's radians under its own column names.
    got = bengal_hp.evaluate(labels, CONV / "openface_noisy.csv", frame="openface", bootstrap=0,
                             pred_columns={"yaw": "pose_Ry", "pitch": "pose_Rx", "roll": "pose_Rz"},
                             convention_checked=True)
    assert got["models"][0]["mae"]["mean"] == pytest.approx(exp["openface_noisy"]["mean"], abs=1e-6)


def test_no_convention_refuses_and_a_wrong_one_warns():
    labels = CONV / "labels.csv"
    with pytest.raises(bengal_hp.PredictionsError) as e:
        bengal_hp.evaluate(labels, CONV / "opal23_noisy.csv", bootstrap=0)
    assert 'frame="opal23"' in str(e.value)
    with pytest.warns(UserWarning, match="opal23"):
        got = bengal_hp.evaluate(labels, CONV / "opal23_noisy.csv", frame="release", bootstrap=0)
    assert not got.ok
    assert got["models"][0]["convention_check"]["accepted"] is False
    with pytest.raises(bengal_hp.InvalidError):
        bengal_hp.evaluate(labels, CONV / "opal23_noisy.csv", bootstrap=0,
                           convention={"sequence": "xyy", "angles": ["pitch", "yaw", "roll"]})
