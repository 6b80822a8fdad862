"""Simulated tower photographs -> flyby process -> flyby static: the hidden position errors.

The simulator's static sources sense the free-stream pressure at their own heights (ports
and noseboom ahead of and above or below the reference point); site.toml declares where they
are, and the static analysis moves the photographed reference height to each source.
"""

import json

import numpy as np
import pytest

from flowangles.cli import main as flowangles
from flyby.cli import main as flyby

KT = 1852 / 3600


def quadratic(c, v):
    return c[0] + c[1] * v + c[2] * v**2


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    root = tmp_path_factory.mktemp("e2e")
    sim, res = root / "sim", root / "res"
    assert flowangles(["simulate", "--out", str(sim), "--small", "--quiet",
                       "--photo-scale", "0.25"]) == 0
    assert flyby(["process", str(sim / "flyby"), "--out", str(res)]) == 0
    assert flyby(["static", str(sim / "flyby"), "--flight",
                  str(sim / "campaign" / "flyby_log.csv"), "--out", str(res)]) == 0
    return sim, res


def test_hidden_position_errors_recovered(chain):
    sim, res = chain
    truth = json.loads((sim / "truth.json").read_text())["position_error"]
    doc = json.loads((res / "position_error.json").read_text())
    v = np.linspace(120, 240, 25) * KT
    for src, tol in (("noseboom", 5.0), ("basic", 3.0)):       # the targets [Pa]
        err = quadratic(doc[src]["coefficients"], v) - quadratic(truth[src]["coefficients"], v)
        assert np.max(np.abs(err)) < tol, (src, err)
    assert doc["noseboom"]["needs_correction"] and not doc["basic"]["needs_correction"]
    assert all(p["status"] == "ok" for p in doc["points"])


def test_source_heights_matter(chain, tmp_path):
    """Without the declared source positions the noseboom fit is off by ~rho g * 8 m sin(theta)."""
    sim, res = chain
    site = (sim / "flyby" / "site.toml").read_text()
    folder = tmp_path / "flyby"
    folder.mkdir()
    lines = [ln for ln in site.splitlines() if not ln.startswith(("static_port_m",
                                                                 "noseboom_static_m"))]
    (folder / "site.toml").write_text("\n".join(lines) + "\n")
    out = tmp_path / "res"
    assert flyby(["static", str(folder), "--flight", str(sim / "campaign" / "flyby_log.csv"),
                  "--flybys", str(res / "flybys.csv"), "--out", str(out)]) == 0
    doc = json.loads((out / "position_error.json").read_text())
    with_pos = json.loads((res / "position_error.json").read_text())
    shift = [p["p_ref_noseboom"] - q["p_ref_noseboom"] for p, q in
             zip(doc["points"], with_pos["points"], strict=True)]
    assert np.max(np.abs(shift)) > 3.0          # the pitch attitude moves the reference
