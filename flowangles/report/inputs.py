"""What the report reads: the campaign, its flight data, the site and the result files.

Every result file is validated here (the contract's layout) and checked against the
manifest of the run that wrote it (:func:`check_result_origin`): the report refuses another
campaign's results, or results computed from inputs that have changed since.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flowangles.calibration.estimates_file import EstimatesFile
from flowangles.calibration.fit_histories import FitHistories
from flowangles.campaign import read_campaign
from flowangles.diagnosis.results_file import DiagnosisFile
from flowangles.timehistories import read_timehistories
from flowangles.windbox.results_file import WindboxFile
from flyby.io.atomic import read_json
from flyby.io.flybys_file import read_flybys_csv
from flyby.io.image_header import check_image
from flyby.io.result_set import check_result_file, same_campaign, sha256_file
from flyby.io.site import read_site
from flyby.static.position_error_file import PositionErrorFile

__all__ = ["OPTIONAL_CHANNELS", "OPTIONAL_FILES", "RESULT_FILES", "WRITTEN_BY", "ReportInputs",
           "check_result_origin", "read_photo", "read_report_inputs", "sha256_of"]

RESULT_FILES = {"flybys": "flybys.csv", "position_error": "position_error.json",
                "estimates": "estimates.json", "windbox": "windbox.json",
                "diagnosis": "diagnosis.json"}
"""The contract's result files the report reads, by role."""

OPTIONAL_FILES = {"fit_timehistories": "fit_timehistories.npz",
                  "windbox_timehistories": "windbox_timehistories.npz"}
"""Optional time-history files, each beside its result file (estimates.json, windbox.json)."""

OPTIONAL_CHANNELS = ("gps_n", "gps_e", "gps_d", "gps_vn", "gps_ve", "gps_vd", "h_rad", "alpha",
                     "beta")
"""Channels that may hold empty cells (NaN) in the flight data the report reads: sensors
recorded at a lower rate or with drop-outs."""


@dataclass(frozen=True, eq=False)
class ReportInputs:
    """Everything the report reads, validated.

    ``files`` maps each role (``"estimates"``, ``"campaign"``, ``"maneuver:dyn_01"`` ...) to
    the path read; ``results`` each role of :data:`RESULT_FILES` to its content (an
    :class:`~flowangles.calibration.estimates_file.EstimatesFile`, a
    :class:`~flowangles.windbox.results_file.WindboxFile`, the JSON dict of the others, or the list
    of flybys.csv rows), absent roles absent; ``flight`` the flight data of each
    maneuver that could be read, ``problems`` the reason for each that could not; ``photo``
    the photograph with detections (RGB array), if one was found.
    """

    campaign: Any
    campaign_dir: Path
    results_dir: Path
    flyby_dir: Path | None
    site: Any
    results: dict[str, Any]
    files: dict[str, Path]
    flight: dict[str, Any]
    timehistories: dict[str, FitHistories]
    overlay: Path | None
    command_line: str
    problems: dict[str, str] = field(default_factory=dict)
    photo: np.ndarray | None = None


def _read_json(path: Path) -> dict:
    doc = read_json(path, "result file")
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: expected a JSON object at the top, got {type(doc).__name__}")
    return doc


WRITTEN_BY = {"flybys": "process", "position_error": "static", "estimates": "calibrate",
              "windbox": "windbox", "diagnosis": "diagnose", "fit_timehistories": "calibrate",
              "windbox_timehistories": "windbox"}
"""The command whose manifest (``manifest_<command>.json``) lists each result file."""


def check_result_origin(role: str, path: Path, doc: Any, campaign, site_path: Path | None
                        ) -> None:
    """Refuse a result file that is not this campaign's, or was computed from inputs that
    have changed since.

    With a manifest beside the file (``manifest_<command>.json``): the file must be the one
    it lists, its campaign this campaign (the same ``campaign.toml``, or a copy with the same
    SHA-256; for the flyby results the same ``site.toml``), and every input it lists
    unchanged. Without one: the ``provenance`` of the JSON, if any, must name this campaign.

    Raises
    ------
    ValueError
        Naming the result file, the campaign it belongs to or the input that changed, and
        the command to run again.
    """
    command = WRITTEN_BY[role]
    manifest = check_result_file(path, command)
    flyby = command in ("process", "static")
    this = site_path if flyby else campaign.path
    what = "site" if flyby else "campaign"
    if manifest is None:
        prov = doc.get("provenance") if isinstance(doc, dict) else None
        if isinstance(prov, dict) and not flyby and isinstance(prov.get("campaign"), str):
            other = Path(prov["campaign"])
            same_path = other.resolve() == campaign.path.resolve()
            name = prov.get("campaign_name")
            if not same_path and name is not None and name != campaign.name:
                raise ValueError(f"{path}: computed for another campaign ({name!r}, "
                                 f"{other}), not {campaign.name!r} ({campaign.path}); run "
                                 f"{command} for this campaign, or use another --results")
        return
    rec = manifest.get("campaign") or {}
    if not same_campaign(rec, this):
        raise ValueError(f"{path}: computed for another {what} ({rec.get('name')!r}, "
                         f"{rec.get('path')}), not {this.resolve()}; run {command} for "
                         f"this {what} "
                         "into this folder, or use another --results")
    # A campaign moved or copied with its files: its inputs are checked where they are now.
    here = this.parent if this is not None else None
    moved = here is not None and rec.get("path") != str(this.resolve())
    for e in manifest.get("inputs", []):
        if not e.get("sha256"):
            continue
        p = here / e["relative"] if moved and e.get("relative") else Path(e["path"])
        if not p.is_file() or sha256_file(p) != e["sha256"]:
            state = "is missing" if not p.is_file() else "has changed since"
            raise ValueError(f"{path}: was computed from {e.get('role')} {p}, which {state} "
                             f"(SHA-256 in {path.parent / f'manifest_{command}.json'}); run "
                             f"{command} again")


def _find_overlay(dirs: Sequence[Path]) -> Path | None:
    for d in dirs:
        for sub in (d, d / "overlays"):
            if sub.is_dir():
                hits = sorted({*sub.glob("*overlay*.png"), *sub.glob("*detections*.png")})
                if hits:
                    return hits[0]
    return None


def read_report_inputs(campaign_dir: str | os.PathLike, results_dir: str | os.PathLike,
                       flyby_dir: str | os.PathLike | None = None,
                       command_line: str = "") -> ReportInputs:
    """Read the campaign, its flight data, the site and whatever result files exist.

    Parameters
    ----------
    campaign_dir : path-like
        Folder with ``campaign.toml`` (or the file itself).
    results_dir : path-like
        Folder with the result files (absent files are fine: their sections are "not run").
    flyby_dir : path-like, optional
        The tower-flyby folder (``site.toml``, photos); default the campaign's sibling folder
        ``flyby`` when it holds a ``site.toml``. Its ``flybys.csv``/``position_error.json``
        are used when the results folder has none.
    command_line : str
        The command that made the report, for the reproducibility block.

    Raises
    ------
    ValueError
        Naming the file and key of a result file that is not in the contract's layout.
    """
    campaign = read_campaign(campaign_dir)
    results = Path(results_dir)
    if results.exists() and not results.is_dir():
        raise ValueError(f"results_dir: {results} is a file, not a folder")
    if flyby_dir is None:
        cand = campaign.folder.parent / "flyby"
        flyby = cand if (cand / "site.toml").is_file() else None
    else:
        flyby = Path(flyby_dir)
        if not flyby.is_dir():
            raise ValueError(f"flyby_dir: no such folder {flyby}")
    files: dict[str, Path] = {"campaign": campaign.path}
    for m in campaign.maneuvers:
        files[f"maneuver:{m.name}"] = m.file
    site = None
    if flyby is not None and (flyby / "site.toml").is_file():
        site = read_site(flyby)
        files["site"] = site.path
        if (flyby / "photos.csv").is_file():
            files["photos"] = flyby / "photos.csv"
    found: dict[str, Any] = {}
    search = [results] + ([flyby] if flyby is not None else [])
    for role, name in RESULT_FILES.items():
        dirs = search if role in ("flybys", "position_error") else [results]
        path = next((d / name for d in dirs if (d / name).is_file()), None)
        if path is None:
            continue
        files[role] = path
        if role == "flybys":
            check_result_origin(role, path, None, campaign, files.get("site"))
            found[role] = read_flybys_csv(path)
            continue
        doc = _read_json(path)
        check_result_origin(role, path, doc, campaign, files.get("site"))
        if role == "estimates":
            found[role] = EstimatesFile.from_document(doc, path)
        elif role == "windbox":
            found[role] = WindboxFile.from_document(doc, path)
        elif role == "position_error":
            found[role] = PositionErrorFile.from_document(doc, path)
        else:
            found[role] = DiagnosisFile.from_document(doc, path)
    th: dict[str, FitHistories] = {}
    for role, beside in (("fit_timehistories", "estimates"), ("windbox_timehistories",
                                                              "windbox")):
        if beside in files and (files[beside].parent / OPTIONAL_FILES[role]).is_file():
            path = files[beside].parent / OPTIONAL_FILES[role]
            check_result_origin(role, path, None, campaign, files.get("site"))
            th[role] = read_timehistories(path)
            files[role] = path
    flight, problems = {}, {}
    for m in campaign.maneuvers:
        try:
            flight[m.name] = campaign.load(m, allow_nan=OPTIONAL_CHANNELS)
        except ValueError as exc:   # the report lists it; the analyses have said their word
            problems[m.name] = str(exc)
    base = files["flybys"].parent if "flybys" in files else (
        files["position_error"].parent if "position_error" in files else None)
    overlay = _find_overlay([d for d in (base, results, flyby) if d is not None])
    photo = None
    if overlay is not None:
        files["photo"] = overlay
        photo = read_photo(overlay)
    return ReportInputs(campaign, campaign.folder, results, flyby, site, found, files, flight,
                        th, overlay, command_line, problems, photo)


def read_photo(path: str | os.PathLike, max_px: int = 1600) -> np.ndarray:
    """A photograph as an RGB uint8 array, reduced to at most `max_px` on its long side."""
    from PIL import Image, UnidentifiedImageError  # Pillow comes with matplotlib

    check_image(path, "overlay photograph")     # its size from the header, before decoding
    try:
        with Image.open(path) as im:
            im = im.convert("RGB")
            im.thumbnail((max_px, max_px))
            return np.asarray(im)
    except (OSError, UnidentifiedImageError, Image.DecompressionBombError) as exc:
        raise ValueError(f"{path}: not a readable image ({exc})") from None


sha256_of = sha256_file
"""SHA-256 of a file's bytes, hex (the manifests' own, :func:`flyby.io.result_set.sha256_file`)."""
