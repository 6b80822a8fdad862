"""Tower-flyby photographs to heights above the runway: ``flybys.csv`` (issue 4).

Per photograph (:func:`flyby.photogrammetry.photo_measure.measure_photo`): marker lights -> camera
orientation (known centre) -> aircraft silhouette, fuselage tips and reference point ->
height, the lateral offset of the flight path from the apparent fuselage length
(:func:`flyby.physics.height.height_from_length`). Manual picks of the picks file
(:mod:`flyby.io.picks`, made with ``flyby pick``) take precedence over the automatic detection
for the photographs they cover; their rows say ``method = manual``.

Then, for photographs of the same pass taken by two cameras (different cameras within
`pair_window_s`), the lateral position from both (:func:`flyby.physics.height.triangulate` in the
cross-runway plane, which does not care about the time between the exposures) replaces the
single-photo one where it is better determined (cameras on both sides of the runway, or
far apart: two cameras side by side on one tower do not fix the lateral position), and
each photograph's height is its own ray at that lateral position.

Every photograph gets a row; a photograph that gives no height gets a ``status`` saying why
(missing file, unreadable image, camera not in the site file, too few lights, no aircraft,
...) and empty numbers: nothing crashes, nothing is invented. Besides ``flybys.csv`` the
folder gets ``flybys_details.json`` (pose, image points, lateral-position source, picks used
per photo); the annotated overlays of ``flyby process --overlays`` are drawn and written by
:func:`flyby.photogrammetry.overlay.write_overlays` from the measurements of the result.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from flyby.io.atomic import write_json
from flyby.io.flybys_file import FlybyRow, write_flybys_csv
from flyby.io.image_header import check_image
from flyby.io.picks import read_picks
from flyby.io.site import PhotoRecord, read_photos, read_site
from flyby.photogrammetry.crosschecks import (
    PHOTO_RADIO_STD_M,
    heights_agree,
    radio_offset,
    radio_outliers,
)
from flyby.photogrammetry.pair_triangulation import triangulate_pair as _triangulate
from flyby.photogrammetry.photo_measure import PhotoMeasurement, measure_photo
from flyby.physics.height import fuselage_from_endpoints

__all__ = ["PhotoMeasurement", "ProcessResult", "measure_photo", "process_folder",
           "read_image", "CENTRELINE_Y_STD_M"]

#: A two-camera lateral position replaces the centreline assumption of a photo when its
#: standard deviation is below this [m] (passes stray from the centreline by metres).
CENTRELINE_Y_STD_M = 3.0


@dataclass(frozen=True)
class ProcessResult:
    """Rows written, and where.

    `measurements` are those of the rows (two cameras combined, the radio altimeter's
    verdict); `photo_measurements` each photograph's own (its camera alone, after the second
    look), which :func:`flyby.photogrammetry.overlay.write_overlays` draws. Both have one
    per row of ``photos.csv``, in its order.
    """

    rows: tuple[FlybyRow, ...]
    measurements: tuple[PhotoMeasurement, ...]
    flybys_csv: Path
    details_json: Path
    photo_measurements: tuple[PhotoMeasurement, ...]

    @property
    def n_ok(self) -> int:
        return sum(r.status == "ok" for r in self.rows)


def read_image(path: str | os.PathLike) -> np.ndarray | None:
    """RGB uint8 image of a PNG/JPEG file, or None if it cannot be read.

    Raises
    ------
    ValueError
        Naming the file, when its header gives more pixels than
        :data:`flyby.io.image_header.MAX_IMAGE_PIXELS`: it is refused before it is decoded, also
        when :func:`process_folder` is called from Python (the command checks every photo
        before it starts).
    """
    if not Path(path).is_file():
        return None
    try:
        check_image(path)
    except OSError:
        return None
    data = np.fromfile(str(path), dtype=np.uint8)
    if data is None or data.size == 0:
        return None
    img = cv2.imdecode(data, cv2.IMREAD_COLOR)
    return None if img is None else cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def _task(args, **extra):
    path, site_cam, lights, names, dims, opts, picks = args
    image = read_image(path)
    if image is None:
        return PhotoMeasurement("unreadable image", method="manual" if picks else "auto")
    return measure_photo(image, site_cam, lights, **dims, **opts, picks=picks,
                         light_names=names, **extra)


def flight_direction(m: PhotoMeasurement, length_m: float) -> float | None:
    """+1 or -1: which way along the runway's x the aircraft of an ``ok`` measurement
    flies (its nose from its tail, in 3D), or None if the detection could not tell."""
    det = m.detection
    if m.status != "ok" or det is None or m.camera is None \
            or det.nose_evidence.startswith("ambiguous") or m.method != "auto":
        return None
    try:
        n3, t3, _ = fuselage_from_endpoints(m.camera, det.nose_px, det.tail_px, length_m)
    except ValueError:
        return None
    return float(np.sign(n3[0] - t3[0])) or None


#: Two cameras' fuselage pitch angles (each from its own fuselage tips) may differ by this
#: much [deg] (tips of a side view to 0.5 px, of an oblique one to 2 px).
PITCH_TOL_DEG = 2.5

#: Statuses of a photo worth a second look with the other camera's prediction.
_RETRY = ("no aircraft found", "no fuselage", "too little of the fuselage",
          "detection not credible", "nose and tail ambiguous", "aircraft cut by the crop",
          "the fuselage axis leaves")


def _second_look(records, meas, tasks_by_index, window_s, length_m):
    """Photos without a credible height, or disagreeing with the other camera of their
    pass, are measured again looking where the other camera puts the aircraft (the two
    cameras fire together) and with its direction of flight for the nose."""
    out = list(meas)
    ok = [i for i, m in enumerate(meas) if m.status == "ok"]
    for i, m in enumerate(meas):
        if i not in tasks_by_index or m.camera is None:
            continue
        partners = [j for j in ok if j != i and records[j].camera != records[i].camera
                    and abs(records[j].time - records[i].time) <= window_s
                    and flight_direction(meas[j], length_m) is not None]
        if not partners:
            continue
        j = min(partners, key=lambda k: abs(records[k].time - records[i].time))
        p = meas[j]
        if m.status == "ok":
            agree, _ = heights_agree(m.height.height_m, m.height.height_std_m,
                                     p.height.height_m, p.height.height_std_m,
                                     records[j].time - records[i].time)
            if agree and flight_direction(m, length_m) == flight_direction(p, length_m):
                continue
            if flight_direction(m, length_m) is not None and \
                    m.detection.nose_evidence == "fin and taper":
                continue                  # as decisive as the partner: the pair check decides
        elif not m.status.startswith(_RETRY):
            continue
        again = _task(tasks_by_index[i], predicted_m=p.height.position_m,
                      flight_direction=flight_direction(p, length_m))
        if again.status == "ok":
            agree, _ = heights_agree(again.height.height_m, again.height.height_std_m,
                                     p.height.height_m, p.height.height_std_m,
                                     records[j].time - records[i].time)
            if agree or m.status != "ok":
                out[i] = again
    return out


def _pitch_deg(m: PhotoMeasurement) -> float:
    p = m.height.pitch_rad if m.height is not None else math.nan
    return math.degrees(p) if math.isfinite(p) else math.nan


def _radio_check(records, meas, radio, single=None):
    """Each photo's height against the radio altimeter over a second about its time
    (:func:`flyby.photogrammetry.crosschecks.radio_outliers`: beyond 3 sigma, after the radio's
    constant offset): the disagreeing ones are flagged. A two-camera height that disagrees is one
    of the two photos' fault: a photo whose own single-camera height (`single`, the
    measurements before the pairing) agrees with the radio altimeter keeps that one."""
    ok = [i for i, m in enumerate(meas) if m.status == "ok" and m.height is not None]
    h_r = [radio(records[i].time - 0.5, records[i].time + 0.5) for i in ok]
    cam = [meas[i].height.height_m for i in ok]
    std = [meas[i].height.height_std_m for i in ok]
    statuses, _ = radio_outliers(cam, std, h_r, radio_std_m=PHOTO_RADIO_STD_M)
    offset, scatter = radio_offset(cam, h_r, std, radio_std_m=PHOTO_RADIO_STD_M)
    out = list(meas)
    for i, st, hr in zip(ok, statuses, h_r, strict=True):
        if st == "ok":
            continue
        alone = single[i] if single is not None else None
        if meas[i].lateral_source == "two cameras" and alone is not None \
                and alone.status == "ok" and alone.height is not None and math.isfinite(hr) \
                and abs(alone.height.height_m - hr - offset) <= 3.0 * math.hypot(
                    alone.height.height_std_m, scatter):
            out[i] = alone              # its own height, not the pair's
            continue
        out[i] = replace(meas[i], status=st)
    return out


def _radio_model(records, meas, radio):
    """The radio altimeter as the cameras see it: ``(radio(t0, t1) + offset, scatter)``,
    its constant offset from the single-camera heights of the ``ok`` photos and its
    scatter about them (:func:`flyby.photogrammetry.crosschecks.radio_offset`, floor
    :data:`flyby.photogrammetry.crosschecks.PHOTO_RADIO_STD_M`) [m]."""
    cam, std, rad = [], [], []
    for rec, m in zip(records, meas, strict=True):
        if m.status == "ok" and m.height is not None:
            cam.append(m.height.height_m)
            std.append(m.height.height_std_m)
            rad.append(radio(rec.time - 0.5, rec.time + 0.5))
    offset, scatter = radio_offset(cam, rad, std, radio_std_m=PHOTO_RADIO_STD_M)

    def shifted(t0, t1):
        return radio(t0, t1) + offset

    return shifted, scatter


#: The lateral position of the two cameras' reference points (triangulated) and the one a
#: photo's fuselage length gives must agree within this many combined std.
LATERAL_SIGMA = 3.0


def _lateral_disagreement(recs, ms, tri) -> str | None:
    """Why the triangulated lateral position `tri` disagrees with the one a photo's fuselage
    length gives (beyond :data:`LATERAL_SIGMA` combined std), or None: the reference point
    of one photo is then not where its tips put it (an axis shifted or tilted by clutter),
    although the two heights may agree."""
    if tri is None or not math.isfinite(tri.y_plane_std_m):
        return None
    for rec, m in zip(recs, ms, strict=True):
        if m.lateral_source != "length" or not math.isfinite(m.height.y_plane_std_m):
            continue
        lim = LATERAL_SIGMA * math.hypot(tri.y_plane_std_m, m.height.y_plane_std_m)
        if not abs(tri.y_plane_m - m.height.y_plane_m) <= lim:
            return (f"cameras disagree on the lateral position: {rec.camera}'s fuselage "
                    f"length gives {m.height.y_plane_m:+.2f} m, the two cameras "
                    f"{tri.y_plane_m:+.2f} m (limit {lim:.2f} m)")
    return None


def _pair_status(recs, ms, radio, theta=None, radio_std_m=PHOTO_RADIO_STD_M, tri=None):
    """None if the single-camera heights, fuselage pitches and lateral positions (each
    photo's from its fuselage length, and `tri`'s from both reference points) of the photos
    `ms` agree, else a status per photo (the radio altimeter, its offset taken out, with
    scatter `radio_std_m`, and the log's pitch attitude `theta`, side with one where they
    can)."""
    a, b = ms
    dt = recs[1].time - recs[0].time
    agree, lim = heights_agree(a.height.height_m, a.height.height_std_m, b.height.height_m,
                               b.height.height_std_m, dt)
    pa, pb = _pitch_deg(a), _pitch_deg(b)
    pitch_ok = not (math.isfinite(pa) and math.isfinite(pb)) or abs(pa - pb) <= PITCH_TOL_DEG
    lateral = _lateral_disagreement(recs, ms, tri)
    if agree and pitch_ok and lateral is None:
        return None
    if not agree:
        text = (f"cameras disagree: {recs[0].camera} {a.height.height_m:.2f} m, "
                f"{recs[1].camera} {b.height.height_m:.2f} m (limit {lim:.2f} m)")
    elif not pitch_ok:
        text = (f"cameras disagree on the fuselage's pitch: {recs[0].camera} {pa:.1f} deg, "
                f"{recs[1].camera} {pb:.1f} deg (limit {PITCH_TOL_DEG:g} deg)")
    else:
        text = lateral
    if radio is None:
        return [text + "; no radio altimeter to side with either"] * 2
    sides = []
    for rec, m in zip(recs, ms, strict=True):
        h_r = radio(rec.time - 0.5, rec.time + 0.5)
        lim_r = 3.0 * math.hypot(m.height.height_std_m, radio_std_m)
        ok_h = math.isfinite(h_r) and abs(m.height.height_m - h_r) <= lim_r
        th = theta(rec.time - 0.5, rec.time + 0.5) if theta is not None else math.nan
        ok_p = not (math.isfinite(th) and math.isfinite(_pitch_deg(m))) or \
            abs(_pitch_deg(m) - math.degrees(th)) <= PITCH_TOL_DEG
        sides.append(ok_h and ok_p)
    if sides[0] == sides[1]:
        return [text + ("; the radio altimeter sides with neither" if not sides[0] else
                        "; the radio altimeter cannot tell them apart")] * 2
    return [f"ok ({text}; kept: the radio altimeter agrees)" if s_ else
            f"{text}; the radio altimeter sides with the other camera" for s_ in sides]


def _pair(records: list[PhotoRecord], meas: list[PhotoMeasurement], window_s: float,
          radio=None, theta=None):
    """Cross-check the two cameras of a pass, then replace the lateral position by the
    two-camera one where they fix it better than the photo alone.

    Two photos of different cameras within `window_s` whose single-camera heights disagree
    (:func:`flyby.photogrammetry.crosschecks.heights_agree`), or fuselage pitches, or whose
    triangulated lateral position disagrees with one's fuselage length
    (:func:`_lateral_disagreement`) are both flagged (their heights stay in the details, not in
    ``flybys.csv``), unless the radio altimeter (``radio(t0, t1)``, the reference point's height
    [m]) agrees with one of them: that one is kept alone.
    """
    out = list(meas)
    ok = [i for i, m in enumerate(meas) if m.status == "ok"]
    radio_std = PHOTO_RADIO_STD_M
    if radio is not None:
        radio, radio_std = _radio_model(records, meas, radio)
    partner = {}
    for i in ok:
        partners = [j for j in ok if records[j].camera != records[i].camera
                    and abs(records[j].time - records[i].time) <= window_s]
        if partners:
            partner[i] = min(partners, key=lambda k: abs(records[k].time - records[i].time))
    flagged = set()
    for i, j in partner.items():
        lo, hi = min(i, j), max(i, j)
        st = _pair_status([records[lo], records[hi]], [meas[lo], meas[hi]], radio, theta,
                          radio_std, _triangulate(meas[lo], meas[hi]))
        if st is None:
            continue
        mine = st[0] if i == lo else st[1]
        if mine.startswith("ok ("):
            continue                             # keeps its own single-camera height
        out[i] = replace(meas[i], status=mine)
        flagged.add(i)
    for i, j in partner.items():
        if i in flagged or j in flagged:
            continue
        a, b = meas[i], meas[j]
        tri = _triangulate(a, b)
        if tri is None:
            continue                                  # cameras that cannot triangulate
        alone = a.height.y_plane_std_m if a.lateral_source == "length" else CENTRELINE_Y_STD_M
        if math.isfinite(tri.y_plane_std_m) and tri.y_plane_std_m < alone:
            # the point is on a's ray (cross-plane triangulation with a first), and its
            # covariance counts each photo's pixel and orientation errors once
            hr = replace(tri, method="triangulation")
            out[i] = replace(a, height=hr, lateral_source="two cameras",
                             method="manual" if "manual" in (a.method, b.method) else "auto")
    return out


def _row(rec: PhotoRecord, m: PhotoMeasurement) -> FlybyRow:
    rms = m.pose.reprojection_rms_px if m.pose is not None else math.nan
    if m.status != "ok" or m.height is None:
        return FlybyRow(rec.file, rec.camera, rec.time, method=m.method,
                        lights_used=m.lights_used, reprojection_px=rms, status=m.status)
    hr = m.height
    return FlybyRow(rec.file, rec.camera, rec.time, height_m=hr.height_m,
                    height_std_m=hr.height_std_m, x_m=float(hr.position_m[0]),
                    y_m=float(hr.position_m[1]), method=m.method, lights_used=m.lights_used,
                    reprojection_px=rms, status="ok")


def _details(rec: PhotoRecord, m: PhotoMeasurement) -> dict:
    d: dict = {"file": rec.file, "camera": rec.camera, "time": rec.time, "status": m.status,
               "method": m.method, "picks_used": list(m.manual), "lights_used": m.lights_used}
    if m.pose is not None:
        d["orientation_deg"] = m.pose.orientation_deg
        d["orientation_std_deg"] = np.degrees(m.pose.std_rad)
        d["reprojection_px"] = m.pose.reprojection_rms_px
    if m.detection is not None:
        d.update(nose_px=m.detection.nose_px, tail_px=m.detection.tail_px,
                 reference_px=m.detection.reference_px, length_px=m.detection.length_px)
    if m.height is not None:
        d.update(position_m=m.height.position_m, height_std_m=m.height.height_std_m,
                 y_std_m=m.height.y_plane_std_m, lateral_source=m.lateral_source,
                 pitch_deg=math.degrees(m.height.pitch_rad)
                 if math.isfinite(m.height.pitch_rad) else None)
    return d


def process_folder(photo_dir: str | os.PathLike, out_dir: str | os.PathLike | None = None, *,
                   workers: int = 2, pair_window_s: float = 0.5,
                   centreline: bool = False, light_sigma_px: float = 1.6,
                   use_picks: bool = True, flight: str | os.PathLike | None = None,
                   progress: Callable[[int, int], None] | None = None) -> ProcessResult:
    """Measure every photograph of ``photos.csv`` and write ``flybys.csv`` into `out_dir`.

    Parameters
    ----------
    photo_dir : path-like   folder with ``site.toml``, ``photos.csv`` and the photographs.
    out_dir : path-like, optional   default `photo_dir`.
    workers : int   processes (the photographs are independent).
    pair_window_s : float   photos of two cameras this close in time are one pass [s];
        0 disables the two-camera lateral position.
    centreline : bool   assume y = 0 for single photographs.
    light_sigma_px : float   PSF standard deviation of the lights [px].
    use_picks : bool   use the picks file of `photo_dir` (``picks.json``) where it has
        picks; False: automatic detection everywhere.
    flight : path-like, optional   a flight log with ``h_rad`` (the radio altimeter): when
        the two cameras of a pass disagree, the photo whose height the radio altimeter
        (and the pitch the log's ``theta``) confirms is kept (else both are flagged); a
        photo whose height disagrees with the radio altimeter beyond 3 sigma is flagged.
    progress : callable(done, total), optional

    Raises
    ------
    ValueError, FileNotFoundError
        For a bad argument, or a site file, photo list or picks file that cannot be used
        (the message names the file and what is wrong in it).
    """
    photo_dir = Path(photo_dir)
    out = Path(out_dir) if out_dir is not None else photo_dir
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if pair_window_s < 0:
        raise ValueError(f"pair_window_s must be >= 0 s, got {pair_window_s}")
    if not light_sigma_px > 0:
        raise ValueError(f"light_sigma_px must be > 0, got {light_sigma_px}")
    site = read_site(photo_dir)
    records = read_photos(photo_dir)
    radio = theta = None
    if flight is not None:
        from flyby.io.flightdata import read_flight_data
        from flyby.static.flyby_passes import reduce_log
        from flyby.static.static_io import radio_height_function

        fd = read_flight_data(flight, max_gap_factor=None)
        fd.require(["h_rad"], "the radio altimeter cross-check of flyby process --flight")
        radio = radio_height_function(fd, site)
        if "theta" in fd:
            def theta(t0, t1, _t=fd.t, _th=fd["theta"]):
                return reduce_log(_t, _th, t0, t1)
    picks = read_picks(photo_dir, light_names=site.light_names,
                       photo_files=[r.file for r in records]) if use_picks else {}
    lights, names = site.light_positions, site.light_names
    dims = dict(fuselage_length_m=site.fuselage_length_m,
                fuselage_diameter_m=site.fuselage_diameter_m,
                reference_station_m=site.reference_station_m)
    opts = dict(light_sigma_px=light_sigma_px, centreline=centreline)
    meas: list[PhotoMeasurement | None] = [None] * len(records)
    tasks, index = [], []
    for k, rec in enumerate(records):
        path = rec.resolve(photo_dir)
        method = "manual" if rec.file in picks else "auto"
        if rec.camera not in site.camera_names:
            meas[k] = PhotoMeasurement(f"camera {rec.camera!r} is not in the site file",
                                       method=method)
        elif not path.is_file():
            meas[k] = PhotoMeasurement("missing file", method=method)
        else:
            tasks.append((path, site.camera(rec.camera), lights, names, dims, opts,
                          picks.get(rec.file)))
            index.append(k)
    done = len(records) - len(tasks)
    if progress is not None:
        progress(done, len(records))
    if workers > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool:
            for k, m in zip(index, pool.map(_task, tasks), strict=True):
                meas[k] = m
                done += 1
                if progress is not None:
                    progress(done, len(records))
    else:
        for k, t in zip(index, tasks, strict=True):
            meas[k] = _task(t)
            done += 1
            if progress is not None:
                progress(done, len(records))
    if pair_window_s > 0:
        meas = _second_look(records, meas, dict(zip(index, tasks, strict=True)),
                            pair_window_s, site.fuselage_length_m)
    final = _pair(records, meas, pair_window_s, radio, theta) if pair_window_s > 0 else meas
    if radio is not None:
        final = _radio_check(records, final, radio, meas)
    rows = tuple(_row(r, m) for r, m in zip(records, final, strict=True))
    csv_path = write_flybys_csv(out / "flybys.csv", list(rows))
    details = write_json(out / "flybys_details.json",
                         {"photos": [_details(r, m) for r, m in zip(records, final,
                                                                    strict=True)]})
    return ProcessResult(rows, tuple(final), csv_path, details, tuple(meas))
