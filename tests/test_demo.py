"""`flowangles demo` and the chain of commands behind it and behind `flowangles report`."""

from flowangles.cli import main
from flowangles.pipeline import calibration_steps, run_steps


def test_demo_small(tmp_path, capsys):
    assert main(["demo", "--small", "--out", str(tmp_path / "d")]) == 0
    out = capsys.readouterr().out
    assert "$ flowangles simulate" in out and "$ flowangles calibrate" in out
    assert "demo finished" in out
    assert (tmp_path / "d" / "results" / "estimates.json").is_file()
    assert (tmp_path / "d" / "results" / "report.html").is_file()


def test_chain_order_and_needs(tmp_path):
    assert main(["simulate", "--out", str(tmp_path / "s"), "--small", "--quiet"]) == 0
    steps = calibration_steps(tmp_path / "s" / "campaign", tmp_path / "r", tmp_path / "s" /
                              "flyby", report_out=tmp_path / "r")
    names = [s.name for s in steps]
    assert names[0] == "process" and names[-1] == "report"
    for s in steps:
        assert all(names.index(n) < names.index(s.name) for n in s.needs)
    cal = next(s for s in steps if s.name == "calibrate")
    assert "--position-error" in cal.argv
    # Without a flyby folder the calibration runs without the position error.
    steps = calibration_steps(tmp_path / "s" / "campaign", tmp_path / "r", None)
    assert [s.name for s in steps][0] == "calibrate"


def test_run_steps_skips_what_exists_and_unmet_needs(tmp_path):
    assert main(["simulate", "--out", str(tmp_path / "s"), "--small", "--quiet"]) == 0
    res = tmp_path / "r"
    res.mkdir()
    (res / "estimates.json").write_text("{}")
    steps = [s for s in calibration_steps(tmp_path / "s" / "campaign", res, None)
             if s.name in ("calibrate", "windbox")]
    lines = []
    done = run_steps([s for s in steps if s.name == "calibrate"], only_missing=True,
                     log=lines.append)
    assert done == {"calibrate": 0} and not lines      # taken as done: not run
    (res / "estimates.json").unlink()
    done = run_steps([s for s in steps if s.name == "windbox"], log=lines.append)
    assert done == {} and "skipped (needs calibrate)" in lines[-1]


def test_diagnose_subset_of_maneuvers(tmp_path, capsys):
    assert main(["simulate", "--out", str(tmp_path / "s"), "--small", "--quiet",
                 "--no-photos"]) == 0
    camp = str(tmp_path / "s" / "campaign")
    assert main(["diagnose", camp, "--max-maneuvers", "0", "--out", str(tmp_path)]) == 2
    assert "--max-maneuvers must be >= 1" in capsys.readouterr().err
    assert main(["diagnose", camp, "--max-maneuvers", "2", "--no-figures", "--quiet",
                 "--out", str(tmp_path / "d")]) == 0
    import json

    doc = json.loads((tmp_path / "d" / "diagnosis.json").read_text())
    assert doc["provenance"]["command"].count("--max-maneuvers 2") == 1
