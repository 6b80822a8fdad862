"""Nothing lost, nothing wrong passed on: results written as one unit, no writes outside --out.

Each command writes its results into a staging folder beside them, renames it (the commit
point), moves the files into place and writes ``manifest_<command>.json`` last; a lock keeps
two runs apart; readers check the manifests. Tested on the simulator's small campaign: runs
killed with SIGKILL, two runs into one folder, output folders that cannot take results,
hostile names and paths, and a report given another campaign's results.
"""

import errno
import fcntl
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import flyby.io.result_set as rset
from flowangles.cli import main as flowangles_main
from flyby.cli import main as flyby_main
from flyby.io.result_set import (
    OWNED,
    OutputFolderError,
    ResultMismatchError,
    ResultSet,
    check_result_file,
    inside_folder,
    read_manifest,
    recover,
    safe_name,
    verify,
)

SAFE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    """The simulator's small campaign without photographs."""
    root = tmp_path_factory.mktemp("sim")
    assert flowangles_main(["simulate", "--out", str(root), "--small", "--no-photos",
                            "--quiet"]) == 0
    assert verify(root, "simulate") == []          # written as one unit too
    assert "campaign/campaign.toml" in read_manifest(root, "simulate")["files"]
    return root


@pytest.fixture(scope="module")
def old_results(sim, tmp_path_factory):
    """A complete earlier calibration (dynamic and sideslip maneuvers: with sideslips.png).

    Exit status 0, the one right answer: the campaign is the seeded simulator's (known truth,
    no fault), the dynamic maneuvers determine every default parameter and the calibration is
    deterministic, so the fit converges and passes its plausibility checks. (1 would be a
    failed or implausible fit; 2, 3 bad input or environment.)"""
    out = tmp_path_factory.mktemp("old") / "results"
    rc = flowangles_main(["calibrate", str(sim / "campaign"), "--out", str(out), "--quiet",
                          "--kinds", "dynamic,sideslip"])
    assert rc == 0
    assert verify(out, "calibrate") == []
    assert "sideslips.png" in read_manifest(out, "calibrate")["files"]
    return out


def _calibrate_cmd(campaign: Path, out: Path, kinds: str = "dynamic") -> list[str]:
    return [sys.executable, "-m", "flowangles", "calibrate", str(campaign), "--out", str(out),
            "--quiet", "--kinds", kinds]


def _owned(out: Path, command: str) -> set[str]:
    return {p.relative_to(out).as_posix() for pat in OWNED[command] for p in out.glob(pat)
            if p.is_file()}


def _state(out: Path, old: dict) -> str:
    """'old' or 'new' after what the next reader does (complete a pending commit); fails on
    anything else: a file not the manifest's, a file of another run beside them."""
    assert recover(out, "calibrate")
    assert verify(out, "calibrate") == []
    man = read_manifest(out, "calibrate")
    assert _owned(out, "calibrate") == set(man["files"])
    if man == old:
        return "old"
    assert "fit_dyn_01.png" not in man["files"]     # the new run: the sideslip only
    assert "fit_ssl_01.png" in man["files"]
    doc = json.loads((out / "estimates.json").read_text())
    assert doc["provenance"]["options"]["kinds"] == ["sideslip"]
    return "new"


# ----------------------------------------------------------------------------- kills

def test_sigkill_at_random_points_leaves_old_or_new_complete_set(tmp_path, sim, old_results):
    """The new run (the sideslip only: other figures; it exits 0 with a warning that tau_q
    went to a bound, which this test does not need) is killed at 5 random points of its
    duration over a complete earlier result."""
    old = read_manifest(old_results, "calibrate")
    ref = tmp_path / "ref"
    shutil.copytree(old_results, ref)
    t0 = time.monotonic()
    subprocess.run(_calibrate_cmd(sim / "campaign", ref, "sideslip"), check=False,
                   capture_output=True)
    duration = time.monotonic() - t0
    assert _state(ref, old) == "new"
    rng = np.random.default_rng(15)
    states = []
    for k, at in enumerate(np.sort(rng.uniform(0.4, 1.0, 5)) * duration):
        out = tmp_path / f"kill{k}"
        shutil.copytree(old_results, out)
        proc = subprocess.Popen(_calibrate_cmd(sim / "campaign", out, "sideslip"),
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            proc.wait(at)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGKILL)
            proc.wait()
        states.append(_state(out, old))
    assert set(states) <= {"old", "new"}
    # what a killed run left (its staging folder, a hidden temporary file of an older
    # version) is removed by the next run; the files of other commands are left alone
    out = tmp_path / "kill0"
    (out / ".calibrate.staging").mkdir(exist_ok=True)
    (out / ".calibrate.staging" / "fit_timehistories.npz").write_bytes(b"x" * 1000)
    (out / ".fit_timehistories.npz.k2j3.tmp").write_bytes(b"x" * 1000)
    (out / ".flybys.csv.abcd.tmp").write_bytes(b"other command's")
    subprocess.run(_calibrate_cmd(sim / "campaign", out, "sideslip"), check=False,
                   capture_output=True)
    assert _state(out, old) == "new"
    hidden = sorted(p.name for p in out.iterdir() if p.name.startswith("."))
    assert hidden == [".calibrate.lock", ".flybys.csv.abcd.tmp"]


class Killed(BaseException):
    """Stands for SIGKILL: nothing after it runs."""


@pytest.mark.parametrize("crash_at", range(9))
def test_kill_at_each_step_of_the_commit(tmp_path, monkeypatch, crash_at):
    """A kill after each rename of the commit (the window a random kill rarely hits)."""
    out = tmp_path / "out"

    def write(files: dict[str, bytes]) -> None:
        with ResultSet(out, "calibrate", software="test") as rs:
            for name, data in files.items():
                (rs.staging / name).parent.mkdir(parents=True, exist_ok=True)
                (rs.staging / name).write_bytes(data)

    write({"estimates.json": b"old", "fit_a.png": b"old a", "fit_b.png": b"old b",
           "overview.png": b"old o"})
    old = read_manifest(out, "calibrate")
    new = {"estimates.json": b"new", "fit_a.png": b"new a", "fit_c.png": b"new c",
           "overview.png": b"new o", "k_vs_mach.png": b"new k"}
    real, calls = os.replace, []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) > crash_at:
            raise Killed
        real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    try:
        write(new)
        finished = True
    except Killed:
        finished = False
    monkeypatch.setattr(os, "replace", real)
    # before anyone completes the commit: the old manifest still vouches for its files, or
    # there is none (being replaced); never a manifest over files of another run
    man = read_manifest(out, "calibrate", complete=False)
    if man is not None and (out / ".calibrate.commit").exists():
        assert man == old
    # the next reader completes it: the old set or the new one, whole
    assert verify(out, "calibrate") == []
    got = {p: (out / p).read_bytes() for p in _owned(out, "calibrate")}
    # the first rename (staging -> commit) is the commit point; 5 files and the manifest follow
    assert got == (new if crash_at >= 1 else {"estimates.json": b"old", "fit_a.png": b"old a",
                                             "fit_b.png": b"old b", "overview.png": b"old o"})
    assert finished == (crash_at >= 7)
    assert not (out / ".calibrate.commit").exists()


# ----------------------------------------------------------------------------- two runs

def _hostile_campaign(sim: Path, dest: Path) -> Path:
    shutil.copytree(sim / "campaign", dest)
    toml = dest / "campaign.toml"
    toml.write_text(toml.read_text().replace('name = "dyn_01"',
                                             'name = "a/../../../x/evil$x^2$"'))
    return dest


def test_two_runs_into_one_out_do_not_mix_and_names_stay_inside(tmp_path, sim):
    camp = _hostile_campaign(sim, tmp_path / "camp")
    out = tmp_path / "deep" / "out"
    first = subprocess.Popen(_calibrate_cmd(camp, out), stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    lock = out / ".calibrate.lock"
    t_end = time.monotonic() + 30
    while not (lock.is_file() and f"pid {first.pid}," in lock.read_text()):
        assert first.poll() is None and time.monotonic() < t_end, first.communicate()
        time.sleep(0.02)
    second = subprocess.run(_calibrate_cmd(camp, out, "dynamic,sideslip"), text=True,
                            capture_output=True)
    assert second.returncode == 3
    assert f"output folder {out}: another run of 'calibrate' is writing into it " \
           f"(pid {first.pid}, started" in second.stderr
    _, err = first.communicate(timeout=60)
    assert first.returncode == 0, err            # the dynamic maneuvers: a plausible fit
    assert verify(out, "calibrate") == []
    man = read_manifest(out, "calibrate")
    assert man["argv"][man["argv"].index("--kinds") + 1] == "dynamic"
    assert man["pid"] == first.pid
    assert _owned(out, "calibrate") == set(man["files"])
    # the hostile maneuver name became a plain file name inside --out, nothing outside
    assert all(SAFE.fullmatch(p.name) for p in out.iterdir() if not p.name.startswith("."))
    assert not [p for p in out.iterdir() if p.is_dir()]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["camp", "deep"]
    assert sorted(p.name for p in (tmp_path / "deep").iterdir()) == ["out"]
    figs = sorted(n for n in man["files"] if n.startswith("fit_") and n.endswith(".png"))
    assert len(figs) == 2 and figs[1] == "fit_dyn_02.png"
    assert figs[0].startswith("fit_a_.._.._.._x_evil_x_2_")


# ----------------------------------------------------------------------------- the output folder

def _commands(sim: Path, out: Path) -> dict[str, tuple]:
    camp, fly = str(sim / "campaign"), str(sim / "flyby")
    return {
        "calibrate": (flowangles_main, ["calibrate", camp, "--out", str(out)]),
        "windbox": (flowangles_main, ["windbox", camp, "--out", str(out)]),
        "diagnose": (flowangles_main, ["diagnose", camp, "--out", str(out)]),
        "report": (flowangles_main, ["report", camp, "--out", str(out)]),
        "process": (flyby_main, ["process", fly, "--out", str(out)]),
        "static": (flyby_main, ["static", fly, "--flight", str(sim / "campaign" /
                                                                "flyby_log.csv"),
                                "--out", str(out)]),
        "simulate": (flowangles_main, ["simulate", "--out", str(out), "--small", "--quiet"]),
        "intrinsics": (flyby_main, ["intrinsics", str(sim), "--square-mm", "40", "--out",
                                    str(out / "cam.toml")]),
    }


@pytest.fixture
def no_computation(monkeypatch):
    """Fail the test if a command starts its computation."""
    def boom(*a, **k):
        raise AssertionError("the computation started")

    import flowangles.calibration.io as cio
    import flowangles.pipeline as pl
    import flowangles.simulation.simulator as sm
    import flowangles.windbox.io as wio
    import flyby.commands.intrinsics as ci
    import flyby.commands.process as cp  # imported before its names are patched
    import flyby.commands.static as cs
    import flyby.photogrammetry.process as fp

    for mod, name in ((cio, "load_maneuvers"), (wio, "load_windboxes"),
                      (fp, "process_folder"), (cp, "process_folder"),
                      (cs, "static_from_files"), (pl, "run_steps"),
                      (sm, "build_campaign"), (ci, "calibrate_folder")):
        monkeypatch.setattr(mod, name, boom)


@pytest.mark.parametrize("command", sorted(OWNED))
@pytest.mark.parametrize("case", ["file", "under_a_file", "not_writable", "full"])
def test_unusable_output_folder_is_exit_3_before_the_work(tmp_path, sim, capsys, monkeypatch,
                                                          no_computation, command, case):
    out = tmp_path / "out"
    if case == "file":
        out.write_text("not a folder")
        want = f"output folder {out}: is a file, not a folder"
    elif case == "under_a_file":
        (tmp_path / "plain").write_text("")
        out = tmp_path / "plain" / "results"
        want = f"output folder {out}: cannot be created, {tmp_path / 'plain'} is a file"
    elif case == "not_writable":      # as root chmod does not stop writes: a read-only fs
        real = os.open

        def ro(path, flags, *a):
            if Path(path).name.startswith(".write_test"):
                raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))
            return real(path, flags, *a)

        monkeypatch.setattr(rset.os, "open", ro)
        want = f"output folder {out}: is not writable: Read-only file system"
    else:
        monkeypatch.setattr(rset.shutil, "disk_usage",
                            lambda p: shutil._ntuple_diskusage(10**9, 10**9 - 5000, 5000))
        want = f"output folder {out}: only 0.0 MB free, 32 MB needed"
    main, argv = _commands(sim, out)[command]
    assert main(argv) == 3
    err = capsys.readouterr().err
    assert want in err, err
    assert not (out.is_dir() and any(out.iterdir()))


def test_disk_full_while_writing_keeps_the_previous_results(tmp_path, sim, old_results,
                                                            monkeypatch, capsys):
    out = tmp_path / "out"
    shutil.copytree(old_results, out)
    def files():
        return {p.name: p.read_bytes() for p in out.iterdir() if not p.name.startswith(".")}

    before = files()
    import flyby.io.atomic as atomic

    def full(path, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(atomic, "atomic_write_bytes", full)
    rc = flowangles_main(["calibrate", str(sim / "campaign"), "--out", str(out), "--quiet",
                          "--kinds", "sideslip", "--no-figures"])
    assert rc == 3
    err = capsys.readouterr().err
    assert f"output folder {out}: the results could not be written (the previous results " \
           "are kept): No space left on device" in err
    assert files() == before
    assert verify(out, "calibrate") == []
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == [
        ".calibrate.lock"]


def test_file_size_limit_is_exit_3_and_keeps_the_previous_results(tmp_path, sim, old_results):
    """``ulimit -f``: the write fails with EFBIG (Python ignores SIGXFSZ)."""
    import resource

    out = tmp_path / "out"
    shutil.copytree(old_results, out)
    before = {p.name: p.read_bytes() for p in out.iterdir() if not p.name.startswith(".")}

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (8000, 8000))

    run = subprocess.run(_calibrate_cmd(sim / "campaign", out, "sideslip") + ["--no-figures"],
                         preexec_fn=limit, capture_output=True, text=True)
    assert run.returncode == 3, run.stderr
    assert f"output folder {out}: the results could not be written (the previous results " \
           "are kept): File too large" in run.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir() if not p.name.startswith(".")} \
        == before
    assert verify(out, "calibrate") == []


# ----------------------------------------------------------------------------- names and paths

def test_safe_name():
    assert safe_name("dyn_01") == "dyn_01"
    used: set[str] = set()
    a = safe_name("a/../../x/evil", used)
    assert SAFE.fullmatch(a) and "/" not in a
    assert safe_name("a:../../x/evil", used) != a            # unique
    assert safe_name(".hidden") == "hidden" and safe_name("..") == "_"
    long = safe_name("m" * 500)
    assert len(long) <= 80 and SAFE.fullmatch(long) and long != safe_name("m" * 499)
    assert safe_name("$\\alpha$ run") == "_alpha_run"


@pytest.mark.parametrize("name", ["dyn.csv", "sub/dyn.csv", "sub/../dyn.csv", "./dyn.csv"])
def test_paths_that_stay_inside_are_fine(tmp_path, name):
    assert inside_folder(tmp_path, name, "x") == tmp_path / name


@pytest.mark.parametrize("name, why", [("../dyn.csv", "leaves the folder"),
                                       ("sub/../../dyn.csv", "leaves the folder"),
                                       ("/etc/passwd", "is absolute"),
                                       ("C:/data/dyn.csv", "is absolute")])
def test_paths_that_leave_are_refused(tmp_path, name, why):
    with pytest.raises(ValueError, match=f"where: the path {re.escape(repr(name))} {why}"):
        inside_folder(tmp_path, name, "where")


@pytest.mark.parametrize("file", ["../../outside.csv", "/etc/hostname"])
def test_campaign_file_outside_its_folder_is_refused(tmp_path, sim, capsys, file):
    camp = tmp_path / "camp"
    shutil.copytree(sim / "campaign", camp)
    (tmp_path / "outside.csv").write_text("t\n0\n")
    toml = camp / "campaign.toml"
    text = toml.read_text().replace('file = "dyn_02.csv"', f'file = "{file}"')
    toml.write_text(text)
    line = text.splitlines().index(f'file = "{file}"') + 1
    out = tmp_path / "out"
    assert flowangles_main(["calibrate", str(camp), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{toml}: line {line}: [[maneuver]] 2 ('{file}'): file: the path '{file}'" in err
    assert not out.exists()


@pytest.mark.parametrize("file", ["../photo.jpg", "/tmp/photo.jpg", "a/../../photo.jpg"])
def test_photo_outside_its_folder_is_refused(tmp_path, sim, capsys, file):
    fly = tmp_path / "flyby"
    shutil.copytree(sim / "flyby", fly)
    rows = (fly / "photos.csv").read_text().splitlines()
    rows[2] = f"{file},west,37360.8"
    (fly / "photos.csv").write_text("\n".join(rows) + "\n")
    out = tmp_path / "out"
    assert flyby_main(["process", str(fly), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{fly / 'photos.csv'}: line 3: file: the path '{file}'" in err
    assert not (out / "flybys.csv").exists()


# ----------------------------------------------------------------------------- readers

def test_report_refuses_another_campaigns_results(tmp_path, sim, old_results, capsys):
    other = tmp_path / "other"
    shutil.copytree(sim / "campaign", other)
    toml = other / "campaign.toml"
    toml.write_text(toml.read_text().replace("(seed ", "(flight 2, seed "))
    out = tmp_path / "report"
    assert flowangles_main(["report", str(other), "--results", str(old_results), "--out",
                            str(out), "--no-compute"]) == 2
    err = capsys.readouterr().err
    assert f"{old_results / 'estimates.json'}: computed for another campaign" in err
    assert f"not {toml.resolve()}; run calibrate for this campaign" in err
    assert not (out / "report.html").exists()


def test_windbox_refuses_another_campaigns_estimates(tmp_path, sim, old_results, capsys):
    other = tmp_path / "other"
    shutil.copytree(sim / "campaign", other)
    toml = other / "campaign.toml"
    toml.write_text(toml.read_text().replace("(seed ", "(flight 2, seed "))
    out = tmp_path / "out"
    shutil.copytree(old_results, out)
    assert flowangles_main(["windbox", str(other), "--out", str(out), "--delays",
                            "fixed"]) == 2
    err = capsys.readouterr().err
    assert f"{out / 'estimates.json'}: computed for another campaign" in err
    assert not (out / "windbox.json").exists()


def test_report_refuses_results_of_changed_inputs_and_accepts_a_moved_campaign(
        tmp_path, sim, old_results):
    from flowangles.report import read_report_inputs

    moved = tmp_path / "moved"
    shutil.copytree(sim / "campaign", moved)
    inp = read_report_inputs(moved, old_results)       # the same campaign.toml: accepted
    assert "estimates" in inp.results
    with open(moved / "ssl_01.csv", "a") as fh:
        fh.write("# edited after the calibration\n")
    with pytest.raises(ValueError, match=r"estimates.json: was computed from maneuver:ssl_01 "
                                         r".*ssl_01.csv, which has changed since .*run "
                                         "calibrate again"):
        read_report_inputs(moved, old_results)


def test_readers_refuse_a_result_file_not_its_manifests(tmp_path, old_results):
    out = tmp_path / "out"
    shutil.copytree(old_results, out)
    assert check_result_file(out / "estimates.json", "calibrate")["command"] == "calibrate"
    doc = json.loads((out / "estimates.json").read_text())
    doc["parameters"]["K_alpha"]["value"] = 0.5
    (out / "estimates.json").write_text(json.dumps(doc))
    with pytest.raises(ResultMismatchError, match="estimates.json: not the file .*"
                                                  "manifest_calibrate.json lists"):
        check_result_file(out / "estimates.json", "calibrate")
    assert verify(out, "calibrate") == ["estimates.json: not the file of this manifest "
                                        "(SHA-256 differs)"]
    assert check_result_file(tmp_path / "elsewhere.json", "calibrate") is None


def test_batch_headline_reads_the_files_through_their_checked_readers(tmp_path, old_results):
    """`flowangles batch`'s summary row: the values read_estimates gives; a file against the
    contract (a bool for a value, which json.loads took) is an error naming file and key."""
    from flowangles import read_estimates
    from flowangles.batch import _headline

    out = tmp_path / "out"
    shutil.copytree(old_results, out)
    res, findings, errors = _headline(out)
    est = read_estimates(out / "estimates.json")
    assert res["K_alpha"] == (est.parameters["K_alpha"].value, est.parameters["K_alpha"].std)
    assert set(res) >= {"K_alpha", "K_beta", "tau_alpha"} and not findings and not errors
    doc = json.loads((out / "estimates.json").read_text())
    doc["parameters"]["K_alpha"]["value"] = True
    (out / "estimates.json").write_text(json.dumps(doc))
    (out / "diagnosis.json").write_text(json.dumps({"findings": [{"effect": 3}]}))
    res, findings, errors = _headline(out)
    assert res == {} and findings == ()
    assert len(errors) == 2
    assert re.search(r"estimates.json: parameters.K_alpha: 'value' must be a number", errors[0])
    assert "diagnosis.json" in errors[1]


def test_lock_refuses_a_second_run_in_process(tmp_path):
    with ResultSet(tmp_path, "windbox") as rs:
        (rs.staging / "windbox.json").write_text("{}")
        with pytest.raises(OutputFolderError, match="another run of 'windbox' is writing"):
            with ResultSet(tmp_path, "windbox"):
                pass
        with ResultSet(tmp_path, "diagnose"):       # another command: its own lock
            pass
    fd = os.open(tmp_path / ".windbox.lock", os.O_RDWR)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)    # released at the end
    os.close(fd)
    assert verify(tmp_path, "windbox") == []


@pytest.mark.parametrize("command", sorted(OWNED))
def test_help_documents_the_exit_statuses(command, capsys):
    main = flyby_main if command in ("process", "static", "intrinsics") else flowangles_main
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    for line in ("exit status:", "1  the computation failed", "2  bad input",
                 "3  environment problem", "manifest_<command>.json"):
        assert line in text


def test_one_picker_per_folder_and_a_failed_save_keeps_the_picks(tmp_path, monkeypatch):
    """flyby pick holds the folder's lock for its session (a second picker would overwrite
    the picks the first saves); a save that fails (full disk) says so and keeps the picks."""
    import flyby.gui.picker as pk
    from flyby.io.picks import PhotoPicks, read_picks
    from flyby.io.result_set import exclusive

    with exclusive(tmp_path, "pick"):
        with pytest.raises(OutputFolderError, match=r"another run of 'pick' is writing into "
                                                    r"it \(pid \d+, started .*\); close it"):
            with exclusive(tmp_path, "pick"):
                pass
    with exclusive(tmp_path, "pick"):       # released at the end
        pass
    picker = pk.PointPicker.__new__(pk.PointPicker)   # the saving part, without a photo
    picker.photo_dir = tmp_path
    picker.picks = {"a.jpg": PhotoPicks("a.jpg", nose_px=[10, 20])}
    assert picker.save() == tmp_path / "picks.json"
    picker.picks["b.jpg"] = PhotoPicks("b.jpg", nose_px=[30, 40])

    def full(path, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(pk, "write_picks", lambda d, p: full(d, p))
    assert picker.save() is None
    assert picker.message.startswith("NOT SAVED (No space left on device)")
    assert set(picker.picks) == {"a.jpg", "b.jpg"}                  # kept in the window
    assert set(read_picks(tmp_path)) == {"a.jpg"}                   # the last save, whole
    monkeypatch.undo()
    assert picker.save() is not None and set(read_picks(tmp_path)) == {"a.jpg", "b.jpg"}


def test_a_damaged_manifest_refuses_the_results_beside_it(tmp_path):
    with ResultSet(tmp_path, "calibrate") as rs:
        (rs.staging / "estimates.json").write_text('{"parameters": {}}')
    assert check_result_file(tmp_path / "estimates.json", "calibrate")["command"] == "calibrate"
    for damaged in ("[" * 100_000 + "]" * 100_000, '{"format": "other"}', "\xe9"):
        (tmp_path / "manifest_calibrate.json").write_text(damaged, encoding="latin-1")
        with pytest.raises(ResultMismatchError, match=r"estimates.json: the manifest beside "
                                                      r"it, .*manifest_calibrate.json, cannot be "
                                                      r"read as a manifest of calibrate"):
            check_result_file(tmp_path / "estimates.json", "calibrate")
