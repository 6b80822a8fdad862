"""`flowangles demo` and the chain of commands behind it and behind `flowangles report`."""

import json

import pytest

from flowangles import read_estimates
from flowangles.cli import main
from flowangles.pipeline import calibration_steps, run_steps
from flowangles.report import collect_report
from flowangles.report.sections import fmt_pm


@pytest.mark.slow
def test_demo_small(tmp_path, capsys):
    """The demo runs the chain and its report says what the results hold, and the results
    hold the simulator's truth."""
    assert main(["demo", "--small", "--out", str(tmp_path / "d")]) == 0
    out = capsys.readouterr().out
    assert "$ flowangles simulate" in out and "$ flowangles calibrate" in out
    assert "demo finished" in out
    d = tmp_path / "d"
    assert (d / "results" / "report.html").is_file() and (d / "results" / "report.pdf").is_file()
    est = json.loads((d / "results" / "estimates.json").read_text())
    truth_doc = json.loads((d / "sim" / "truth.json").read_text())
    truth = truth_doc["parameters"]
    assert est["fit"]["success"] is True
    for name in ("K_beta", "tau_alpha", "tau_beta"):
        e = est["parameters"][name]
        assert abs(e["value"] - truth[name]) < 4 * e["std"], (name, e, truth[name])
    # the true K_alpha falls with Mach above 0.5: one K_alpha for all lies within the law
    law = truth_doc["k_law"]["K_alpha"]["per_deg"]
    assert min(law) < est["parameters"]["K_alpha"]["value"] < max(law), law
    report = collect_report(d / "sim" / "campaign", d / "results", d / "sim" / "flyby")
    status = {s.key: s.status for s in report.sections}
    assert all(status[k] == "complete" for k in ("test_program", "flyby", "flow_angles",
                                                 "windbox", "diagnosis")), status
    said = " ".join(report.section("conclusions").text)
    k = est["parameters"]["K_alpha"]
    assert f"K_alpha is {fmt_pm(k['value'], k['std'], '/deg')}" in said, said
    html = (d / "results" / "report.html").read_text(encoding="utf-8")
    assert fmt_pm(k["value"], k["std"], "/deg") in html
    # the report opens with the answers: the summary page's numbers are the result files'
    first = report.sections[0]
    assert first.key == "summary" and first.status == "complete", (first.key, first.status)
    rows = {r[0]: r for r in first.tables[0].rows}
    est_file = read_estimates(d / "results" / "estimates.json")
    for name in ("K_alpha", "K_beta", "tau_alpha"):
        p = est_file.parameters[name]
        assert rows[name][3] == "calibrate (output error)", rows[name]
        shown = rows[name][1].split(" ± ")
        assert abs(float(shown[0]) - p.value) <= 0.51 * 10.0 ** -len(shown[0].split(".")[1]), \
            (name, rows[name], p)


def test_chain_order_and_needs(tmp_path):
    assert main(["simulate", "--out", str(tmp_path / "s"), "--small", "--quiet"]) == 0
    steps = calibration_steps(tmp_path / "s" / "campaign", tmp_path / "r", tmp_path / "s" /
                              "flyby", report_out=tmp_path / "r")
    names = [s.name for s in steps]
    assert names[0] == "process" and names[-1] == "report"
    for s in steps:
        assert all(names.index(n) < names.index(s.name) for n in s.needs)
    # The flyby's position error reaches every fit of the air data, after the static step.
    for name in ("calibrate", "windbox", "diagnose"):
        step = next(s for s in steps if s.name == name)
        assert "--position-error" in step.argv and "static" in step.needs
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


@pytest.mark.slow
def test_diagnose_subset_of_maneuvers(tmp_path, capsys):
    assert main(["simulate", "--out", str(tmp_path / "s"), "--small", "--quiet",
                 "--no-photos"]) == 0
    camp = str(tmp_path / "s" / "campaign")
    assert main(["diagnose", camp, "--max-maneuvers", "0", "--out", str(tmp_path)]) == 2
    assert "--max-maneuvers must be >= 1" in capsys.readouterr().err
    assert main(["diagnose", camp, "--max-maneuvers", "2", "--no-figures", "--quiet",
                 "--out", str(tmp_path / "d")]) == 0
    doc = json.loads((tmp_path / "d" / "diagnosis.json").read_text())
    assert doc["provenance"]["command"].count("--max-maneuvers 2") == 1
