"""The result files read back into objects: estimates.json, windbox.json, findings.

Each reader is checked on a document of the layout its writer gives (the entries the report
and the wind box use), on what it keeps unchanged (``details``: the writer's keys it does
not know), and on every branch of its validation: the file and the key are named.
"""

import json
import math

import numpy as np
import pytest

from flowangles.calibration.estimates_file import EstimatesFile, ParameterEstimate, read_estimates
from flowangles.windbox.results_file import WindboxFile, read_windbox
from flyby.findings import Finding, read_findings

ESTIMATES = {
    "parameters": {
        "K_alpha": {"value": 0.0819, "std": 4e-5, "std_cr": 1e-5, "unit": "1/deg",
                    "std_residual": 3e-5, "std_input_noise": 4e-5},
        "tau_q": {"value": 0.5, "std": 0.3, "unit": "s", "at_bound": True},
        "K_alpha_mach1": {"value": 0.078, "std": 1e-4, "unit": "1/deg", "mach": 0.55,
                          "mach_range": [0.5, 0.6], "band": [0.5, None], "samples": 300},
        "bias_pda": {"value": 131.0, "std": None, "unit": "Pa", "per_maneuver": True,
                     "note": "mean of the 2 per-maneuver values"}},
    "maneuvers": [{"name": "dyn_01", "samples": 1501, "mach": 0.36,
                   "parameters": {"u0": {"value": 150.0, "std": 0.1, "unit": "m/s"}}},
                  {"name": "dyn_02", "samples": 900, "mach": None, "parameters": {}}],
    "fit": {"cost": -1e5, "iterations": 6, "success": False, "converged": True,
            "message": "tau_q is at its bound",
            "problems": [{"kind": "at_bound", "name": "tau_q", "value": 0.5,
                          "message": "tau_q is at its bound 0.5 s"}],
            "warnings": [{"kind": "coloured_residuals", "name": "pda", "value": 18.0,
                          "message": "the residuals are coloured"}],
            "residual_rms": {"pda": 7.7, "pdb": 9.1}, "theil_u": {"pda": 0.01}},
    "manufacturer": {"K_alpha": 0.079},
    "observability": [{"term": "bias_r", "status": "reduced", "through": "theta and phi",
                       "std": 1.9e-4},
                      {"term": "psi0", "status": "unobservable", "through": "nothing",
                       "std": None}],
    "provenance": {"campaign": "/c/campaign.toml", "notes": ["pdb held"], "seconds": 1.2},
}


def test_estimates_are_read_into_objects():
    est = EstimatesFile.from_document(ESTIMATES, "x/estimates.json")
    k = est.parameters["K_alpha"]
    assert isinstance(k, ParameterEstimate)
    assert (k.value, k.std, k.std_cr, k.unit) == (0.0819, 4e-5, 1e-5, "1/deg")
    assert k.details == {"std_residual": 3e-5, "std_input_noise": 4e-5}
    assert est.at_bound == ("tau_q",) and est.value("K_beta") is None
    assert est.parameters["bias_pda"].std is None and est.parameters["bias_pda"].per_maneuver
    assert [m.name for m in est.maneuvers] == ["dyn_01", "dyn_02"]
    assert est.maneuvers[0].parameters["u0"].value == 150.0 and est.maneuvers[1].mach is None
    assert not est.fit.success and est.fit.message == "tau_q is at its bound"
    assert [p.name for p in est.fit.problems] == ["tau_q"]
    assert est.fit.warnings[0].kind == "coloured_residuals"
    assert est.fit.residual_rms == {"pda": 7.7, "pdb": 9.1}
    assert est.fit.details["theil_u"] == {"pda": 0.01} and est.fit.details["converged"]
    assert [o.term for o in est.observability] == ["bias_r", "psi0"]
    assert est.observability[1].std is None
    assert est.notes == ("pdb held",) and est.details == {"manufacturer": {"K_alpha": 0.079}}
    # what the writer wrote comes back unchanged from the objects
    for n, e in est.parameters.items():
        assert e.to_dict() == ESTIMATES["parameters"][n]
    with pytest.raises(TypeError):
        est.parameters["K_beta"] = k                     # frozen


def test_estimates_read_from_the_file(tmp_path):
    p = tmp_path / "estimates.json"
    p.write_text(json.dumps(ESTIMATES))
    est = read_estimates(p)
    assert est.path == p and est.parameters["K_alpha"].value == 0.0819


@pytest.mark.parametrize("change, match", [
    (lambda d: d["parameters"]["K_alpha"].update(value=True), r"parameters.K_alpha: 'value' "
                                                              r"must be a number, got True"),
    (lambda d: d["parameters"]["K_alpha"].update(std="0.1"), r"'std' must be a number or "
                                                             r"null"),
    (lambda d: d.update(maneuvers={"a": 1}), r"'maneuvers' must be a list"),
    (lambda d: d["maneuvers"].append({"samples": 3}), r"maneuvers\[2\] must be an object "
                                                      r"with a 'name'"),
    (lambda d: d["maneuvers"][0]["parameters"].update(u0=5), r"maneuvers\[0\]: "
                                                             r"parameters.u0 must be an object"),
    (lambda d: d["fit"].update(problems=[{"kind": "x"}]), r"fit.problems\[0\] must be an "
                                                          r"object with a 'message'"),
    (lambda d: d["fit"].update(residual_rms={"pda": "big"}), r"fit.residual_rms must map"),
    (lambda d: d.update(fit=[]), r"'fit' must be an object"),
    (lambda d: d.update(observability=[{"status": "x"}]), r"'observability' must be a list"),
    (lambda d: d.update(provenance="me"), r"'provenance' must be an object"),
    (lambda d: d.pop("parameters"), r"key 'parameters' missing"),
])
def test_estimates_validation_names_the_file_and_key(change, match):
    doc = json.loads(json.dumps(ESTIMATES))
    change(doc)
    with pytest.raises(ValueError, match=r"x/estimates.json: .*" + match):
        EstimatesFile.from_document(doc, "x/estimates.json")


WINDBOX = {
    "parameters": {"C_A1": {"value": 12.2, "std": 0.04, "unit": "deg"},
                   "wind_n": {"value": 4.0, "std": 0.01, "unit": "m/s"}},
    "maneuvers": [{"name": "wbx_01", "parameters": {"C_A1": {"value": 12.1, "std": 0.05,
                                                             "unit": "deg"}},
                   "heading_change_deg": 540.0, "success": True, "message": "ok",
                   "innovations": {"nis": {"mean": 6.0, "consistent": True},
                                   "whiteness": {"white": False}}, "passes": 2}],
    "cross_check": {"K_alpha": {"windbox": {"value": 0.08196, "std": 3e-4, "unit": "1/deg"},
                                "output_error": {"value": 0.0819, "std": 4e-5,
                                                 "unit": "1/deg"},
                                "difference": 6e-5, "difference_std": 3.03e-4, "z": 0.2},
                    "K_beta": {"windbox": {"value": 0.0819, "std": float("nan"),
                                           "unit": "1/deg"}}},
    "findings": [{"effect": "time_delay", "channel": None, "maneuver": "wbx_01",
                  "value": 0.3, "std": None, "unit": "-", "explanation": "not white"}],
    "success": True, "message": "", "notes": ["bias_pda held"],
    "consistency": {"wind": {"chi2": 1.0, "dof": 3}}, "std_factors": {"x": 1},
}


def test_windbox_is_read_into_objects(tmp_path):
    p = tmp_path / "windbox.json"
    p.write_text(json.dumps(WINDBOX).replace("NaN", "null"))
    wb = read_windbox(p)
    assert wb.parameters["C_A1"].value == 12.2 and wb.path == p
    box = wb.boxes[0]
    assert (box.name, box.heading_change_deg, box.nis_consistent, box.white) == \
        ("wbx_01", 540.0, True, False)
    assert box.parameters["C_A1"].std == 0.05 and box.details["passes"] == 2
    cc = wb.cross_check["K_alpha"]
    assert cc.output_error.value == 0.0819 and cc.z == 0.2
    assert wb.cross_check["K_beta"].output_error is None
    assert wb.cross_check["K_beta"].windbox.std is None
    assert wb.findings == (Finding("time_delay", None, 0.3, None, "-", "not white",
                                   "wbx_01"),)
    assert wb.notes == ("bias_pda held",) and wb.details["std_factors"] == {"x": 1}
    assert wb.consistency["wind"]["dof"] == 3


@pytest.mark.parametrize("change, match", [
    (lambda d: d.update(maneuvers={"a": 1}), r"'maneuvers' must be a list"),
    (lambda d: d["maneuvers"][0].update(innovations=[]), r"maneuvers\[0\].innovations must "
                                                         r"be an object"),
    (lambda d: d["cross_check"]["K_alpha"]["windbox"].update(value="x"),
     r"cross_check.K_alpha.windbox.value must be a number"),
    (lambda d: d.update(findings={}), r"findings must be a list of findings"),
    (lambda d: d["findings"].append({"value": 1}), r"findings\[1\] must have an 'effect'"),
    (lambda d: d.update(notes="n"), r"'notes' must be a list"),
])
def test_windbox_validation_names_the_file_and_key(change, match):
    doc = json.loads(json.dumps(WINDBOX).replace("NaN", "null"))
    change(doc)
    with pytest.raises(ValueError, match=r"w/windbox.json: .*" + match):
        WindboxFile.from_document(doc, "w/windbox.json")


def test_one_finding_type_for_every_analysis():
    diag = {"effect": "time_delay", "channel": "pdb", "value": 0.13, "std": 5.6e-4,
            "unit": "s", "explanation": "pdb lags the model by 0.13 s",
            "tests": {"lr": 1810.8}, "preferred_over": ["sensor_lag:pdb"]}
    static = {"effect": "flap_dependence", "channel": "pst_nb", "value": -4.2, "std": 1.1,
              "unit": "Pa", "explanation": "depends on the flaps",
              "offsets_by_flaps": {"5": -4.2}}
    a, b = read_findings([diag, static], "f.json: findings")
    assert a.name == "time delay on pdb" and a.size_text == "0.13 +- 0.00056 s"
    assert a.details["tests"] == {"lr": 1810.8} and a.to_dict() == diag
    assert b.to_dict() == static and b.message == "depends on the flaps"
    bare = Finding("turbulence", value=math.nan)
    assert bare.message == "turbulence" and bare.size_text == ""
    for bad, match in ((["x"], r"f\[0\] must be an object"),
                       ([{"effect": "a", "value": "1"}], r"f\[0\]: 'value' must be a number"),
                       ([{"effect": "a", "channel": 3}], r"'channel' must be a string"),
                       ([{"effect": ""}], r"must have an 'effect' name")):
        with pytest.raises(ValueError, match=match):
            read_findings(bad, "f")
    assert read_findings(None, "f") == ()


DIAGNOSIS = {
    "initial_cost": -3.6e5, "final_cost": -4.3e5,
    "findings": [{"effect": "time_delay", "channel": "pdb", "value": 0.13, "std": 5.6e-4,
                  "unit": "s", "cost_before": -3.6e5, "cost_after": -4.3e5,
                  "explanation": "pdb lags", "parameters": {"tau_beta": {"value": 0.13}}}],
    "ambiguous": [{"candidates": ["a", "b"], "separating_maneuver": "dyn_03",
                   "explanation": "a or b explain the residual equally well"}],
    "unexplained": [{"channel": "pda", "maneuver": "dyn_01", "explanation": "pda above"}],
    "symptoms": ["bias_az outside its range"],
    "observability": [{"term": "bias_r", "status": "reduced", "through": "theta",
                       "std": None}],
    "starting_model": ["K_alpha", "K_beta"], "absorbed": [{"effect": "upwash"}],
    "provenance": {"campaign": "c.toml"}, "steps": [],
}


def test_diagnosis_is_read_into_objects(tmp_path):
    from flowangles.diagnosis.results_file import read_diagnosis

    p = tmp_path / "diagnosis.json"
    p.write_text(json.dumps(DIAGNOSIS))
    dg = read_diagnosis(p)
    (f,) = dg.findings
    assert isinstance(f, Finding) and f.name == "time delay on pdb"
    assert f.details["cost_after"] == -4.3e5 and "tau_beta" in f.details["parameters"]
    assert (dg.initial_cost, dg.final_cost, dg.starting_model) == (-3.6e5, -4.3e5,
                                                                  ("K_alpha", "K_beta"))
    assert dg.notes("ambiguous")[0].details["separating_maneuver"] == "dyn_03"
    assert dg.unexplained[0].explanation == "pda above"
    assert dg.symptoms[0].explanation == "bias_az outside its range"
    assert dg.observability[0].term == "bias_r" and dg.provenance == {"campaign": "c.toml"}
    assert dg.details == {"absorbed": [{"effect": "upwash"}], "steps": []}
    with pytest.raises(ValueError, match="kind must be one of"):
        dg.notes("findings")


@pytest.mark.parametrize("change, match", [
    (lambda d: d.update(findings={}), r"'findings' must be a list"),
    (lambda d: d["findings"].append({"effect": 3}), r"findings\[1\] must have an 'effect'"),
    (lambda d: d.update(ambiguous="x"), r"'ambiguous' must be a list"),
    (lambda d: d["unexplained"].append({"channel": "pda"}), r"unexplained\[1\] must have "
                                                            r"an 'explanation'"),
    (lambda d: d["symptoms"].append(4), r"symptoms\[1\] must be an object"),
    (lambda d: d.update(starting_model=[1]), r"'starting_model' must be a list of parameter"),
    (lambda d: d.update(observability=[{}]), r"'observability' must be a list"),
    (lambda d: d.update(provenance=[1]), r"'provenance' must be an object"),
])
def test_diagnosis_validation_names_the_file_and_key(change, match):
    from flowangles.diagnosis.results_file import DiagnosisFile

    doc = json.loads(json.dumps(DIAGNOSIS))
    change(doc)
    with pytest.raises(ValueError, match=r"d/diagnosis.json: .*" + match):
        DiagnosisFile.from_document(doc, "d/diagnosis.json")


def _fit(**kw):
    return {"speed": "vcas", "speed_unit": "m/s", "unit": "Pa", "model": "quadratic",
            "coefficients": [-150.0, 4.0, -0.02], "std": [3.0, 0.1, 0.001],
            "covariance": [[9.0, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 1e-6]],
            "sigma": 2.0, "dof": 13, "level": 0.95, "outliers": [], **kw}


POSITION_ERROR = {
    "noseboom": _fit(verdict="needs its correction", within_tolerance=True,
                     needs_correction=True, outliers=["pass 7: 5.1 sigma"]),
    "basic": _fit(verdict="no correction needed", within_tolerance=True,
                  needs_correction=False),
    "noseboom_mach": {**{k: v for k, v in _fit().items() if k != "speed"}, "x": "mach",
                      "unit": "dp/qc"},
    "by_flaps": {"5": {"noseboom": _fit(), "basic": _fit()}},
    "findings": [{"effect": "flap_dependence", "channel": "pst_nb", "value": -4.2, "std": 1.1,
                  "unit": "Pa", "explanation": "depends on the flaps"}],
    "points": [{"file": "a.jpg", "files": ["a.jpg", "b.jpg"], "pass": "p01", "time": 10.0,
                "vcas": 70.0, "height_m": 45.0, "height_std_m": 0.05,
                "heights_by_camera": {"tower": 45.01, "apron": None}, "p_ref": 100100.0,
                "dp_noseboom": 120.0, "dp_basic": 2.0, "flaps": 5, "extra": 1},
               {"file": "c.jpg", "pass": "p02", "status": "cameras disagree", "vcas": None,
                "outlier_in": ["noseboom"]}],
    "flagged": [], "provenance": {"site": "s.toml"},
}


def test_position_error_is_read_into_objects(tmp_path):
    from flyby.static.position_error_file import read_position_error_file

    p = tmp_path / "position_error.json"
    p.write_text(json.dumps(POSITION_ERROR))
    pe = read_position_error_file(p)
    assert pe.sources == ("noseboom", "basic") and set(pe.fits) == {"noseboom", "basic",
                                                                   "noseboom_mach"}
    nb = pe.fits["noseboom"]
    assert nb.coefficients == (-150.0, 4.0, -0.02) and nb.dof == 13 and nb.needs_correction
    np.testing.assert_allclose(nb.std, [3.0, 0.1, 0.001])
    assert nb(np.array([0.0, 10.0]))[1] == pytest.approx(-150 + 40 - 2)
    assert nb.outliers == ("pass 7: 5.1 sigma",)
    assert pe.fits["noseboom_mach"].x == "mach" and pe.fits["noseboom_mach"].verdict is None
    assert set(pe.by_flaps["5"]) == {"noseboom", "basic"}
    assert pe.findings[0].effect == "flap_dependence"
    a, b = pe.points
    assert (a.label, a.files, a.flaps, a.dp("noseboom"), a.ok) == ("p01", ("a.jpg", "b.jpg"),
                                                                   5.0, 120.0, True)
    assert a.heights_by_camera["tower"] == 45.01 and math.isnan(a.heights_by_camera["apron"])
    assert math.isnan(a.mach) and a.details == {"extra": 1}
    assert not b.ok and math.isnan(b.vcas) and b.outlier_in == ("noseboom",)
    assert pe.used_points == (a,) and pe.details == {"flagged": []}
    with pytest.raises(ValueError, match="source must be one of"):
        a.dp("pitot")
    with pytest.raises(ValueError):
        nb.covariance[0, 0] = 1.0                       # read-only


@pytest.mark.parametrize("change, match", [
    (lambda d: d.update(points={}), r"'points' must be a list of flyby passes"),
    (lambda d: d["points"].append(3), r"points\[2\] must be an object"),
    (lambda d: d["points"][0].update(vcas="fast"), r"points\[0\]: 'vcas' must be a number"),
    (lambda d: d["points"][0].update(heights_by_camera=[1]), r"'heights_by_camera' must be"),
    (lambda d: d["points"][0].update(status=0), r"'status' must be a string"),
    (lambda d: d["noseboom"].update(coefficients=[]), r"noseboom.coefficients must be a "
                                                      r"list of numbers"),
    (lambda d: d["basic"].update(covariance=[[1.0]]), r"basic.covariance must be 3x3"),
    (lambda d: d["basic"].update(covariance="x"), r"basic.covariance must be 3x3"),
    (lambda d: d["noseboom"].update(outliers="p7"), r"noseboom.outliers must be a list"),
    (lambda d: d.update(by_flaps=[1]), r"'by_flaps' must be an object"),
    (lambda d: d["by_flaps"]["5"].update(basic=[]), r"by_flaps.5: basic must be an object"),
    (lambda d: d.update(findings=[{"value": 1}]), r"findings\[0\] must have an 'effect'"),
])
def test_position_error_validation_names_the_file_and_key(change, match):
    from flyby.static.position_error_file import PositionErrorFile

    doc = json.loads(json.dumps(POSITION_ERROR))
    change(doc)
    with pytest.raises(ValueError, match=r"s/position_error.json: .*" + match):
        PositionErrorFile.from_document(doc, "s/position_error.json")


# --- the time-history files: one type (FitHistories), written and read by flowangles.timehistories

def _histories():
    from flowangles.calibration.fit_histories import FitHistories

    rng = np.random.default_rng(11)
    n = 50
    t = np.r_[np.arange(30) * 0.02, 100.0 + np.arange(20) * 0.02]
    pdb = rng.normal(size=n)
    pdb[30:] = np.nan                                     # the second maneuver lacks pdb
    nod = np.full(n, np.nan)
    nod[:30] = rng.normal(size=30)                        # the fit without delays: first only
    return FitHistories(t, ("dyn_01", "ss_01"), ((0, 30), (30, 50)), ("pda", "pdb"),
                        {"pda": rng.normal(size=n), "pdb": pdb},
                        {"pda": rng.normal(size=n), "pdb": rng.normal(size=n)},
                        mach=np.full(n, 0.4), alpha_deg=rng.normal(size=n),
                        beta_deg=rng.normal(size=n), nodelay={"pda": nod},
                        nodelay_names=("dyn_01",), nodelay_label="fit without time delays")


def _same(a, b, rtol=0.0):
    assert (a.names, a.segments, a.channels, a.nodelay_names, a.nodelay_label) == \
        (b.names, b.segments, b.channels, b.nodelay_names, b.nodelay_label)
    np.testing.assert_array_equal(a.t, b.t)                  # t is always kept in float64
    for k in ("mach", "alpha_deg", "beta_deg"):
        np.testing.assert_allclose(getattr(a, k), getattr(b, k), rtol=rtol, atol=0)
    for k in ("measured", "estimated", "nodelay"):
        assert set(getattr(a, k)) == set(getattr(b, k)), k
        for c in getattr(a, k):
            np.testing.assert_allclose(getattr(a, k)[c], getattr(b, k)[c], rtol=rtol, atol=0)


@pytest.mark.parametrize("float32", [False, True])
def test_timehistories_round_trip(tmp_path, float32):
    from flowangles.timehistories import read_timehistories, write_timehistories

    h = _histories()
    back = read_timehistories(write_timehistories(tmp_path / "fit.npz", h, float32=float32))
    _same(h, back, rtol=6e-8 if float32 else 0.0)
    assert back.rows("ss_01") == slice(30, 50) and back.nodelay_of("ss_01", "pda") is None
    # the arrays of the file, in the layout's order, are those the object gives
    assert list(back.arrays()) == list(h.arrays())


def test_timehistories_written_once_read_the_same(tmp_path):
    """The wind box's file: its per-maneuver arrays beside the one layout, read alike."""
    from flowangles.timehistories import npz_bytes, read_timehistories

    h = _histories()
    extra = {"dyn_01/gps_n": np.zeros(30)}
    (tmp_path / "wb.npz").write_bytes(npz_bytes(h, extra=extra))
    _same(h, read_timehistories(tmp_path / "wb.npz"))
    with np.load(tmp_path / "wb.npz") as z:
        assert z.files[0] == "dyn_01/gps_n"
    with pytest.raises(ValueError, match=r"extra: arrays \['t'\] are names of the"):
        npz_bytes(h, extra={"t": np.zeros(3)})


def _damaged(arrays, change):
    a = dict(arrays)
    kind, key, value = change
    if kind == "drop":
        a.pop(key)
    else:
        a[key] = value(np.asarray(a[key]))
    return a


DAMAGE = [
    (("drop", "t", None), r"array 't' missing"),
    (("drop", "maneuver", None), r"array 'maneuver' missing"),
    (("set", "t", lambda v: v[:1]), r"'t' must be 1-D with at least 2 samples"),
    (("set", "measured_pda", lambda v: v[:-1]), r"'measured_pda' has shape \(49,\), 't' has"),
    (("set", "mach", lambda v: v[::2]), r"'mach' has shape \(25,\)"),
    (("set", "nodelay_pda", lambda v: np.array(["x"] * v.size)), r"'nodelay_pda' is not numeric"),
    (("set", "maneuver", lambda v: np.array(["dyn_01", "ss_01"] * 25)),
     r"'maneuver': the rows of dyn_01, ss_01 are not consecutive"),
    (("set", "maneuvers", lambda v: v[::-1]), r"'maneuvers' lists \['ss_01', 'dyn_01'\]"),
    (("set", "channels", lambda v: v[:1]), r"'channels' lists \['pda'\], the arrays"),
    (("drop", "estimated_pda", None), r"'channels' lists \['pda', 'pdb'\]"),
]


@pytest.mark.parametrize("change, match", DAMAGE)
def test_timehistories_damaged_file_names_file_and_array(tmp_path, change, match):
    from flowangles.timehistories import read_timehistories

    p = tmp_path / "fit_timehistories.npz"
    np.savez(p, **_damaged(_histories().arrays(), change))
    with pytest.raises(ValueError, match=match) as e:
        read_timehistories(p)
    assert str(e.value).startswith(f"{p}: ")


def test_timehistories_unreadable_file(tmp_path):
    from flowangles.timehistories import read_timehistories, write_timehistories

    p = write_timehistories(tmp_path / "fit_timehistories.npz", _histories())
    p.write_bytes(p.read_bytes()[:200])                        # cut short
    with pytest.raises(ValueError, match=r"fit_timehistories.npz: not a readable .npz"):
        read_timehistories(p)
    a = {k: v for k, v in _histories().arrays().items()
         if not k.startswith(("estimated_", "channels"))}
    np.savez(p, **a)
    with pytest.raises(ValueError, match=r"no channel with both measured_<channel> and "):
        read_timehistories(p)
