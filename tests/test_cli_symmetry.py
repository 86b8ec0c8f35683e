"""gisif orbits, segment, mirror, symmetries and evaluate (gisif.app.cli.symmetry)."""

import json

import numpy as np
import pytest

from gisif.app.cli import main

from .conftest import SYNTHETIC


def test_cli_orbits_segment_mirror_evaluate(tmp_path, capsys):
    star_file = str(SYNTHETIC / "star.off")
    out = tmp_path / "o.json"
    assert main(["orbits", star_file, "--source", "100", "--source", "0", "--out", str(out)]) == 0
    orbits = json.loads(out.read_text())["orbits"]
    assert [len(o["ids"]) for o in orbits] == [20, 2] and orbits[0]["threshold"] > 0
    assert main(["segment", star_file, "--clusters", "4", "--out", str(tmp_path)]) == 0
    assert np.load(tmp_path / "star.segments.npz")["labels"].shape == (1982,)
    assert main(["mirror", str(SYNTHETIC / "creature.off"), "--refine-k", "80", "--out", str(tmp_path / "m.npz")]) == 0
    assert np.load(tmp_path / "m.npz")["refined"].shape == (1442,)
    assert main(["mirror", str(SYNTHETIC / "creature.off"), "--refine-k", "3", "--out", str(tmp_path / "n.npz")]) == 2
    assert not (tmp_path / "n.npz").exists()
    assert main(["evaluate", star_file, "--symmetry", str(SYNTHETIC / "star.off.symmetry.npz"), "--sources", "5",
                 "--out", str(tmp_path / "e.json")]) == 0
    scores = json.loads((tmp_path / "e.json").read_text())
    assert scores["orbit_precision"] == 1.0 and scores["invariance"]["max"] < 1e-8
    assert main(["orbits", star_file, "--source", "99999", "--out", str(tmp_path / "x.json")]) == 2
    with pytest.raises(SystemExit) as stop:
        main(["segment", star_file, "--clusters", "4", "--smoothing", "-1", "--out", str(tmp_path / "bad")])
    assert stop.value.code == 2 and not (tmp_path / "bad").exists()


def test_cli_symmetries_writes_npz_and_refuses_to_overwrite(tmp_path, capsys):
    from gisif.app.cli import main

    from .conftest import SYNTHETIC

    out = tmp_path / "cup.sym.npz"
    summary = tmp_path / "summary.json"
    assert main(["symmetries", f"--json={summary}", str(SYNTHETIC / "cup.off"), "--k", "40", "--no-cache",
                 "--out", str(out)]) == 0
    assert "2 symmetries, group Cs" in capsys.readouterr().out
    import json

    row = json.loads(summary.read_text())
    row = row["shapes"][0] if "shapes" in row else row
    assert row["order"] == 2 and row["dropped"] == 0
    with np.load(out) as data:
        assert data["maps"].shape == (2, 1024) and str(data["name"]) == "Cs"
        assert data["table"].tolist() == [[0, 1], [1, 0]] and data["reverses"].tolist() == [False, True]
    assert main(["symmetries", str(SYNTHETIC / "cup.off"), "--k", "40", "--no-cache", "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert not list(tmp_path.glob(".*part*"))


def test_cli_evaluate_scores_symmetries(tmp_path, capsys):
    import json

    from gisif.app.cli import main

    from .conftest import SYNTHETIC

    out = tmp_path / "scores.json"
    box = SYNTHETIC / "rounded_box.off"
    argv = ["evaluate", str(box), "--symmetry", str(SYNTHETIC / "rounded_box.off.symmetry.npz"),
            "--k", "40", "--sources", "3", "--refine-k", "40", "--no-cache", "--out", str(out)]
    assert main(argv) == 0
    scores = json.loads(out.read_text())["symmetries"]
    assert scores["recovered"] == scores["true"] == 8 and scores["table_correct"] and scores["name"] == "D2h"
    assert min(scores["exact_fraction"]) == 1.0


def test_cli_mirror_writes_the_map_reports(tmp_path, capsys):
    out = tmp_path / "m.npz"
    assert main(["mirror", str(SYNTHETIC / "creature.off"), "--refine-k", "60", "--out", str(out)]) == 0
    saved = np.load(out)
    assert saved["refined_orientation"] < -0.9 and bool(saved["refined_accepted"])
    assert float(saved["refined_involution"]) > 0.9 and float(saved["refined_tear"]) < 0.01  # issue 39's keys
    assert 0 <= float(saved["raw_fixed_fraction"]) <= 1 and float(saved["refined_confidence"]) > 0.9
    assert "accepted as a mirror" in capsys.readouterr().out


def test_cli_mirror_says_why_a_map_is_rejected_and_what_to_try():
    from gisif.app.cli.symmetry import mirror_summary
    from gisif.symmetry.mirror.report import MapReport

    line = mirror_summary(MapReport(0.56, 0.04, 0.08, 0.4, False, "it keeps the orientation (+0.04)"))
    assert "REJECTED" in line and "keeps the orientation" in line and "--refine-k" in line and "--repair" in line
