"""`flowangles batch`: many campaigns on a Dask LocalCluster, results identical to serial
runs, a failed campaign reported without stopping the others."""

from __future__ import annotations

import csv
import json
import shutil

import pytest

from flowangles.batch import plan_jobs, run_parallel
from flowangles.cli import main

STEP_ARGS = "--no-figures --quiet --kinds dynamic"


def _square_or_fail(x):
    if x == 3:
        raise ValueError("three is refused")
    return x * x


def test_parallel_outcomes_in_order_equal_the_serial_ones_and_a_failure_stays_its_own():
    seen = []
    par = run_parallel(_square_or_fail, range(6), workers=2,
                       progress=lambda o, done, n: seen.append((done, n)))
    ser = run_parallel(_square_or_fail, range(6), serial=True)
    assert [o.value for o in par] == [o.value for o in ser] == [0, 1, 4, None, 16, 25]
    assert [o.index for o in par] == list(range(6))
    assert par[3].error == ser[3].error == "ValueError: three is refused"
    assert sorted(seen) == [(k, 6) for k in range(1, 7)]


def test_bad_arguments_are_named(tmp_path):
    (tmp_path / "c").mkdir()
    with pytest.raises(ValueError, match="--step: 'fly' is not one of"):
        plan_jobs([tmp_path / "c"], tmp_path / "o", "fly")
    with pytest.raises(ValueError, match=r"CAMPAIGN_DIR .*/c: no campaign.toml there"):
        plan_jobs([tmp_path / "c"], tmp_path / "o", "calibrate")


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    root = tmp_path_factory.mktemp("batch")
    for seed in (3, 4):
        assert main(["simulate", "--small", "--no-photos", "--quiet", "--seed", str(seed),
                     "--out", str(root / f"flight{seed}")]) == 0
    shutil.copytree(root / "flight4", root / "broken")
    (root / "broken" / "campaign" / "dyn_01.csv").write_text("t,pda\n0,abc\n")
    return root


def test_batch_on_a_cluster_equals_serial_runs_and_reports_the_broken_campaign(campaigns,
                                                                            capsys):
    dirs = [str(campaigns / n / "campaign") for n in ("flight3", "broken", "flight4")]
    par, ser = campaigns / "par", campaigns / "ser"
    assert main(["batch", *dirs, "--out", str(par), "--step", "calibrate", "--step-args",
                 STEP_ARGS, "--workers", "2", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "1 of 3 campaign(s) failed: broken" in err
    assert main(["batch", *dirs, "--out", str(ser), "--step", "calibrate", "--step-args",
                 STEP_ARGS, "--serial", "--quiet"]) == 1
    for name in ("flight3", "flight4"):
        a = json.loads((par / name / "estimates.json").read_text())["parameters"]
        b = json.loads((ser / name / "estimates.json").read_text())["parameters"]
        assert a == b                                  # identical, to the last digit
        assert set(a) >= {"K_alpha", "tau_alpha"}
    rows = list(csv.DictReader((par / "batch_summary.csv").read_text().splitlines()))
    assert [r["campaign"] for r in rows] == ["flight3", "broken", "flight4"]
    assert [r["status"] for r in rows] == ["ok", "bad input", "ok"]
    assert "dyn_01.csv" in rows[1]["message"]
    k = json.loads((par / "flight3" / "estimates.json").read_text())["parameters"]["K_alpha"]
    assert rows[0]["K_alpha"].startswith(f"{k['value']:.6g} ± ")
    assert "dyn_01.csv" in (par / "broken" / "batch.log").read_text()
