"""`flyby process` and `flyby static` on rendered sets with clutter (issue 13).

Sets of :func:`flyby.simulation.synthetic_flybys.write_flyby_set` at a reduced photo scale: two
cameras firing together on the same side of the runway (the tower and an oblique apron camera), both
flight directions, cloud streaks, a sky gradient, haze, glare and a treeline, a burnt-out
light, three bad photos. The seeds here (5, 6) are not those the detector was tuned on
(1-4) nor those of the benchmark (101-).
"""

import json

import numpy as np
import pytest

from flyby.io.site import read_site
from flyby.photogrammetry.process import process_folder
from flyby.simulation.synthetic_flybys import FlybySetConfig, write_flyby_set
from flyby.simulation.synthetic_passes import KT, quadratic
from flyby.static.static_io import read_flight_log, static_from_files

SETS = {"twin_jet": FlybySetConfig(seed=5, scale=0.3, passes=(0, 1, 3, 9, 12, 14)),
        "business_jet": FlybySetConfig(seed=7, scale=0.3, shape="business_jet",
                                       passes=(0, 9, 13)),
        "turboprop": FlybySetConfig(seed=6, scale=0.3, shape="turboprop",
                                    passes=(0, 4, 10))}
#: What does not hold yet, said so (strict: the day it holds, the mark must go). The
#: turboprop's two-camera height 0.7 m off (its high wing shifts the fitted axis in the
#: tower's view) is now caught by the radio altimeter's measured scatter.
KNOWN: dict[str, str] = {}


@pytest.fixture(scope="module", params=list(SETS))
def processed(request, tmp_path_factory):
    d = tmp_path_factory.mktemp(request.param)
    write_flyby_set(d / "set", SETS[request.param])
    res = process_folder(d / "set", d / "out", flight=d / "set" / "flight_log.csv")
    truth = json.loads((d / "set" / "truth.json").read_text())
    details = {x["file"]: x for x in json.loads(res.details_json.read_text())["photos"]}
    return request.param, d, res, truth, details


def test_nothing_wrong_passes_quietly(processed, request):
    shape, _, res, truth, details = processed
    if shape in KNOWN:
        request.applymarker(pytest.mark.xfail(reason=KNOWN[shape], strict=True))
    photos = {p["file"]: p for p in truth["photos"]}
    two, one = [], []
    for row in res.rows:
        t = photos[row.file]
        if t["bad"] is not None:
            assert row.status != "ok" and np.isnan(row.height_m), row.file
            continue
        if row.status != "ok":
            assert np.isnan(row.height_m)
            continue
        err = row.height_m - t["reference_height_m"]
        assert abs(err) < max(0.5, 4 * row.height_std_m), (row.file, err, row.height_std_m)
        (two if details[row.file]["lateral_source"] == "two cameras" else one).append(err)
    good = sum(p["bad"] is None for p in truth["photos"])
    if shape == "twin_jet":     # the business jet is 10 px thick in the apron's view here
        assert len(two) + len(one) >= 0.6 * good
        assert len(two) >= 2
    if two:
        assert np.sqrt(np.mean(np.square(two))) < 0.10
    if one:
        assert np.sqrt(np.mean(np.square(one))) < 0.3
    for r in res.rows:
        kind = photos[r.file]["bad"]
        if kind == "unreadable":
            assert r.status == "unreadable image"
        elif kind == "early":
            assert r.status.startswith("no aircraft found")
        elif kind == "border":
            assert "border" in r.status or r.status.startswith("no aircraft found")


@pytest.mark.parametrize("processed", ["twin_jet"], indirect=True)   # six passes; others 3
def test_static_fit_on_the_cluttered_set(processed):
    shape, d, res, truth, _ = processed
    cal = static_from_files(read_site(d / "set"), res.flybys_csv,
                            read_flight_log(d / "set" / "flight_log.csv"))
    # over the speeds of its six passes (120-200 kt): beyond them a quadratic of six passes
    # extrapolates, and 0.01-0.05 m of height (a fifth of a std) moved its 240 kt value from
    # 1.7 to 3.1 Pa (basic), while within them it stayed 0.6-0.7 Pa
    v = np.linspace(120, max(p["kias"] for p in truth["passes"]), 41) * KT
    for src, tol in (("basic", 3.0), ("noseboom", 5.0)):
        err = np.max(np.abs(cal.speed_fits[src].predict(v) - quadratic(truth[src], v)))
        assert err < tol, (src, err)
    doc = cal.to_json()
    assert {f["pass"] for f in doc["flagged"]} == {p.name for p in cal.points
                                                   if p.status != "ok"} | {
        f["pass"] for f in doc["flagged"] if f["left_out_of"] != "all"}
    assert all(p["status"] for p in doc["points"])
