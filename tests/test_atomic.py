"""Results are written atomically: the old file or the new one, never half of each."""

import json
import os

import numpy as np
import pytest

import flyby.io.atomic as atomic


def test_write_json_numpy_and_nan(tmp_path):
    path = atomic.write_json(tmp_path / "sub" / "r.json",
                             {"a": np.float64(1.5), "b": np.arange(3), "c": float("nan"),
                              "d": (np.int64(2), True), "e": tmp_path})
    data = json.loads(path.read_text())
    assert data == {"a": 1.5, "b": [0, 1, 2], "c": None, "d": [2, True], "e": str(tmp_path)}


def test_failed_write_keeps_old_file(tmp_path, monkeypatch):
    target = tmp_path / "estimates.json"
    target.write_text("old")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        atomic.atomic_write_text(target, "new")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["estimates.json"]


def test_interrupted_serialisation_writes_nothing(tmp_path):
    target = tmp_path / "r.json"
    with pytest.raises(TypeError):
        atomic.write_json(target, {"x": object()})
    assert not target.exists()


def test_replaces_existing(tmp_path):
    target = tmp_path / "a.txt"
    atomic.atomic_write_text(target, "one")
    atomic.atomic_write_bytes(target, b"two")
    assert target.read_bytes() == b"two"


def test_permissions_are_those_of_a_normal_file(tmp_path):
    old = os.umask(0o022)
    try:
        path = atomic.atomic_write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o644
