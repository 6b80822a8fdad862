"""The point picker driven by synthetic mouse and key events on an Agg canvas; `flyby pick`."""

import json
import shutil

import numpy as np
import pytest
from flyby_photos_fixture import LOW, NAMES, make_folder
from matplotlib.backend_bases import KeyEvent, MouseEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flyby.clikit import build_parser, run_cli
from flyby.gui.picker import GRAB_PX, PointPicker, gui_backend
from flyby.io.picks import read_picks
from flyby.photogrammetry.process import process_folder


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    d = tmp_path_factory.mktemp("picker_src")
    return d, make_folder(d)


@pytest.fixture()
def folder(rendered, tmp_path):
    src, truth = rendered
    d = tmp_path / "photos"
    shutil.copytree(src, d)
    return d, truth


def picker(d, **kw):
    times = iter(f"2024-05-03T10:00:{k:02d}+00:00" for k in range(60))
    fig = Figure(figsize=(8, 5.5), dpi=72)
    FigureCanvasAgg(fig)
    p = PointPicker(d, figure=fig, user="tester", clock=lambda: next(times), **kw)
    fig.canvas.draw()
    return p


def _display(p, uv):
    return p.ax.transData.transform(np.asarray(uv, float))


def mouse(p, name, uv, button=1):
    x, y = _display(p, uv)
    ev = MouseEvent(name, p.fig.canvas, x, y, button=button)
    p.fig.canvas.callbacks.process(name, ev)


def click(p, uv, to=None, button=1):
    mouse(p, "button_press_event", uv, button)
    if to is not None:
        mouse(p, "motion_notify_event", to, button)
    mouse(p, "button_release_event", uv if to is None else to, button)


def key(p, k, uv=(5.0, 5.0)):
    x, y = _display(p, uv)
    p.fig.canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", p.fig.canvas,
                                                               k, x, y))


def saved(d):
    return read_picks(d)


def test_prefilled_with_the_automatic_detections(folder):
    d, truth = folder
    p = picker(d)
    r, a = truth["p0_east.png"], p.auto_points()
    assert a.status == "ok" and p.record.file == "p0_east.png"
    for kind in ("nose", "tail", "reference"):
        assert np.linalg.norm(getattr(a, f"{kind}_px") - getattr(r, f"{kind}_px")) < 1.5
    visible = [i for i, s in enumerate(r.light_state) if s == "visible"]
    pred = p.predicted_lights()
    assert {NAMES[i] for i in visible} <= set(pred)
    assert max(np.linalg.norm(pred[NAMES[i]] - r.light_px[i]) for i in visible) < 0.3
    assert all(not manual for _, manual in p.shown_points().values())
    assert "1/4  p0_east.png (east)" in p.ax.get_title(loc="left")
    assert not p.picks_file.exists()                      # nothing picked, nothing written


def test_click_places_saves_and_undo_restores(folder):
    d, truth = folder
    p = picker(d)
    r = truth["p0_east.png"]
    key(p, "n")
    nose = r.nose_px + [0.4, -0.3]
    click(p, nose + [0.0, 40.0])                          # away from every shown point
    key(p, "t")
    click(p, r.tail_px + [0.0, 40.0])
    got = saved(d)["p0_east.png"]
    assert np.allclose(got.nose_px, nose + [0, 40], atol=1e-6)
    assert np.allclose(got.tail_px, r.tail_px + [0, 40], atol=1e-6)
    assert got.picked_by == "tester" and got.picked_at == "2024-05-03T10:00:01+00:00"
    key(p, "u")
    got = saved(d)["p0_east.png"]
    assert got.tail_px is None and got.nose_px is not None
    key(p, "ctrl+z")
    assert "p0_east.png" not in saved(d)
    assert json.loads(p.picks_file.read_text())["photos"] == {}
    assert p.undo() is False and "nothing to undo" in p.ax.get_title(loc="left")


def test_drag_moves_a_prefilled_point(folder):
    d, _ = folder
    p = picker(d)
    auto_tail = p.auto_points().tail_px
    assert p.mode == "nose"
    click(p, auto_tail + [0.3, 0.2], to=auto_tail + [3.0, 1.0])   # grab the tail, drag it
    got = saved(d)["p0_east.png"]
    assert np.allclose(got.tail_px, auto_tail + [3.0, 1.0], atol=1e-6)
    assert got.nose_px is None and got.reference_px is None
    assert p.shown_points()["tail"][1] is True                     # now a manual point
    # a point farther than GRAB_PX screen pixels is not grabbed: the click places the nose
    far = auto_tail + [0.0, 3 * GRAB_PX / abs(p.ax.transData.get_matrix()[1, 1])]
    click(p, far)
    got = saved(d)["p0_east.png"]
    assert np.allclose(got.nose_px, far, atol=1e-6) and np.allclose(got.tail_px,
                                                                    auto_tail + [3, 1])


def test_lights_by_name_and_delete(folder):
    d, truth = folder
    p = picker(d)
    key(p, "l")
    key(p, "]")
    key(p, "]")
    assert p.target == f"light:{NAMES[2]}" and NAMES[2] in p.ax.get_title(loc="left")
    uv = np.array([300.0, 500.0])
    click(p, uv)
    assert np.allclose(saved(d)["p0_east.png"].lights[NAMES[2]], uv)
    assert p.target == f"light:{NAMES[3]}"                         # the next one is selected
    key(p, "[")
    assert p.target == f"light:{NAMES[2]}"
    key(p, "x", uv + [1.0, 0.5])                                   # delete the pick there
    assert "p0_east.png" not in saved(d)
    key(p, "x", uv)
    assert "no manual pick to delete" in p.ax.get_title(loc="left")


def test_lights_predicted_from_picked_lights_without_automatic_detection(folder):
    d, truth = folder
    r = truth["bumped.png"]
    p = picker(d, photo="bumped.png", auto=False)
    assert p.auto_points().status == "automatic detection off" and p.predicted_lights() == {}
    visible = [i for i, s in enumerate(r.light_state) if s == "visible"]
    key(p, "l")
    for i in visible[:3]:
        p.light = i
        click(p, r.light_px[i])
    pred = p.predicted_lights()
    others = visible[3:]
    assert others and max(np.linalg.norm(pred[NAMES[i]] - r.light_px[i]) for i in others) < 0.5


def test_navigation_undo_across_photos_and_reload(folder):
    d, truth = folder
    p = picker(d)
    key(p, "r")
    click(p, [700.0, 600.0])
    key(p, "right")
    assert p.record.file == "p0_west.png"
    key(p, "n")
    click(p, [100.0, 100.0])
    key(p, "left")
    assert p.record.file == "p0_east.png"
    key(p, "pageup")
    assert p.record.file == "bumped.png"                           # wraps around
    key(p, "u")                                                    # undoes the west nose
    assert p.record.file == "p0_west.png" and "p0_west.png" not in saved(d)
    again = picker(d, photo="p0_east.png")                         # reload from the file
    assert np.allclose(again.current.reference_px, [700.0, 600.0])
    assert again.shown_points()["reference"][1] is True
    with pytest.raises(ValueError, match="not listed in photos.csv"):
        picker(d, photo="nope.png")
    with pytest.raises(ValueError, match="no light 'Z9'"):
        again.place("light:Z9", [1.0, 1.0])
    with pytest.raises(ValueError, match="index must be in 0..3"):
        again.show(4)


def test_zoom_and_pan(folder):
    d, _ = folder
    p = picker(d)
    x0 = p.ax.get_xlim()
    centre = np.array([400.0, 300.0])
    x, y = _display(p, centre)
    ev = MouseEvent("scroll_event", p.fig.canvas, x, y, button="up", step=1)
    p.fig.canvas.callbacks.process("scroll_event", ev)
    x1 = p.ax.get_xlim()
    assert np.diff(x0)[0] / np.diff(x1)[0] == pytest.approx(1.25)
    assert np.allclose(p.ax.transData.inverted().transform((x, y)), centre)  # fixed point
    a = np.array([500.0, 400.0])
    mouse(p, "button_press_event", a, button=3)
    mouse(p, "motion_notify_event", a + [20.0, 10.0], button=3)
    mouse(p, "button_release_event", a + [20.0, 10.0], button=3)
    assert np.allclose(np.array(p.ax.get_xlim()), np.array(x1) - 20.0)
    assert "p0_east.png" not in saved(d)                            # panning places nothing
    key(p, "h")
    assert np.allclose(p.ax.get_xlim(), (-0.5, 1367.5))
    key(p, "a")
    lo, hi = p.ax.get_xlim()
    auto = p.auto_points()
    assert lo < auto.tail_px[0] < auto.nose_px[0] < hi and hi - lo < 500


def test_picks_reach_flyby_process(folder, tmp_path):
    d, truth = folder
    r = truth["low_east.png"]
    p = picker(d)
    key(p, "right")
    key(p, "right")
    assert p.record.file == "low_east.png" and "no aircraft" in p.auto_points().status
    key(p, "n")
    click(p, r.nose_px)
    key(p, "t")
    click(p, r.tail_px)
    key(p, "s")
    row = {x.file: x for x in process_folder(d, tmp_path, workers=1).rows}["low_east.png"]
    assert row.status == "ok" and row.method == "manual"
    assert abs(row.height_m - LOW[0][2]) < 0.3


def test_pick_command_without_a_display(folder, capsys):
    d, _ = folder
    assert gui_backend() is None                                   # tests run on Agg
    parser = build_parser("flyby", "test", "0", ["flyby.commands.pick"])
    assert run_cli(parser, ["pick", str(d)]) == 2
    err = capsys.readouterr().err
    assert "needs a graphical display" in err and "picks.json" in err and str(d) in err
    assert run_cli(parser, ["pick", str(d), "--photo", "nope.png"]) == 2
    assert "--photo 'nope.png' is not listed" in capsys.readouterr().err
    assert run_cli(parser, ["pick", str(d), "--light-sigma", "0"]) == 2
    assert "--light-sigma must be > 0" in capsys.readouterr().err
    p = picker(d)
    click(p, [10.0, 10.0])
    assert run_cli(parser, ["pick", str(d), "--list"]) == 0
    out = capsys.readouterr().out
    assert "picks for 1 of 4 photographs" in out and "p0_east.png: nose by tester" in out


def test_a_point_the_reader_would_refuse_is_not_placed(folder):
    """Outside the photo, or a reference point off the fuselage: said in the title, not
    saved (the picks file always reads back)."""
    d, _ = folder
    p = picker(d, auto=False)
    h, w = p._shape
    p.place("nose", [w + 5.0, 10.0])
    assert p.message.startswith(f"not placed: nose_px [{w + 5:g}, 10] lies outside the "
                                f"photograph ({w} x {h} px)")
    assert p.current.nose_px is None and not (d / "picks.json").exists()
    p.place("nose", [300.0, 200.0])
    p.place("tail", [200.0, 200.0])
    p.place("reference", [280.0, 260.0])
    assert p.message.startswith("not placed: reference_px [280, 260] is not on the fuselage")
    assert p.current.reference_px is None
    p.place("reference", [280.0, 201.0])
    assert np.allclose(read_picks(d)[p.record.file].reference_px, [280.0, 201.0])
