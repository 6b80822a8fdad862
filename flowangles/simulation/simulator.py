"""The flight-test simulator: a synthetic ATTAS campaign with every true value known.

:func:`build_campaign` assembles the campaign from its parts:

* :mod:`flowangles.simulation.config` -- what a maneuver is (:class:`ManeuverSpec`) and what
  the simulation depends on (:class:`SimulationConfig`, seeded random streams);
* :mod:`flowangles.simulation.campaign_program` -- the paper's program (:func:`default_campaign`):
  32 dynamic maneuvers (elevator 3-2-1-1, rudder and aileron doublets) at FL90/160/240 over
  Mach 0.25-0.6, six steady-heading sideslips up to +/-10 deg, two level acceleration runs,
  two wind boxes of about 700 s at 8000 and 16000 ft with GPS, the 16 tower flybys of
  Table 1 at 150 ft;
* :mod:`flowangles.simulation.flight` -- trim, pilot programs and the RK4 integration of
  batches of maneuvers, and the true flight at any time (Hermite states with exact
  derivatives, so delayed signals ``y(t - tau)`` come from the flight itself);
* :mod:`flowangles.simulation.sensors` -- the recording (:func:`simulate_maneuvers` here);
* :mod:`flowangles.simulation.flyby_passes` -- the flyby site, the tower cameras, the truth of each
  photograph (:func:`photo_truth`) and the flyby log.

Every public name of those modules that callers use is importable from here.
:mod:`flowangles.simulation.io` writes the result.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flowangles.simulation.campaign_program import (
    ACCEL_TABLE,
    DYNAMIC_TABLE,
    FLYBY_TABLE,
    SIDESLIP_TABLE,
    WINDBOX_TABLE,
    default_campaign,
)
from flowangles.simulation.config import (
    FT,
    KINDS,
    KT,
    ManeuverSpec,
    SimulationConfig,
    flight_condition,
    rng_stream,
)
from flowangles.simulation.flight import (
    SCALAR_BATCH,
    ManeuverBatch,
    integrate_batch,
    prepare_batch,
    truth_function,
)
from flowangles.simulation.flyby_passes import (
    NOSE_TIP,
    REFERENCE_STATION,
    PhotoTruth,
    flyby_log_channels,
    pass_photos,
    runway_from_ned,
    site_document,
    tower_cameras,
)
from flowangles.simulation.sensors import TrueSample, record

__all__ = [
    "KINDS", "FT", "KT", "ManeuverSpec", "SimulationConfig", "SimulatedManeuver", "PhotoTruth",
    "Campaign", "default_campaign", "simulate_maneuvers", "build_campaign", "photo_truth",
    "flight_condition", "runway_from_ned", "rng_stream", "DYNAMIC_TABLE", "SIDESLIP_TABLE",
    "ACCEL_TABLE", "WINDBOX_TABLE", "FLYBY_TABLE", "NOSE_TIP", "REFERENCE_STATION",
    "SCALAR_BATCH",
]

TruthFunction = Callable[[NDArray], TrueSample]


@dataclass(frozen=True)
class SimulatedManeuver:
    """A flown maneuver: its spec, the recorded channels (flight-data clock, SI) and truth."""

    spec: ManeuverSpec
    channels: dict[str, NDArray]
    truth: dict[str, Any]

    @property
    def file(self) -> str:
        """The maneuver's file name in the campaign folder."""
        return f"{self.spec.name}.csv"


@dataclass(frozen=True)
class Campaign:
    """The simulated campaign in memory (written by :mod:`flowangles.simulation.io`)."""

    config: SimulationConfig
    maneuvers: tuple[SimulatedManeuver, ...]
    flyby_log: dict[str, NDArray]
    site: dict[str, Any]
    cameras_truth: tuple[dict[str, Any], ...]
    photos: tuple[PhotoTruth, ...]


def _recorded(truth_at: TruthFunction, spec: ManeuverSpec, config: SimulationConfig
              ) -> dict[str, NDArray]:
    """The recorded channels of `spec` on the flight-data clock: the sensors of
    :func:`flowangles.simulation.sensors.record` (GPS in wind boxes or with ``gps_all``, the radio
    altimeter in flybys), plus control surfaces de, da, dr [rad] and flaps [deg]."""
    rate = config.windbox_rate_hz if spec.kind == "windbox" else config.rate_hz
    t = np.arange(int(np.floor(spec.duration * rate + 1e-9)) + 1) / rate
    idx = zlib.crc32(spec.name.encode())
    eff = config.effects
    gps = spec.kind == "windbox" or config.gps_all
    ch = record(truth_at, t, eff, lambda name: rng_stream(config.seed, "noise:" + name, idx),
                gps=gps, radalt=spec.kind == "flyby", ground_elevation=config.runway_elevation)
    # the heading is recorded continuous; only one that would leave +/-2 pi (beyond what the
    # flight-data reader accepts) is wrapped to (-pi, pi]
    if np.max(np.abs(ch["psi"])) > 2 * np.pi:
        ch["psi"] = np.mod(ch["psi"] + np.pi, 2 * np.pi) - np.pi
    s = truth_at(t)
    ch["de"], ch["da"], ch["dr"] = (s.controls[:, j] for j in range(3))
    ch["flaps"] = np.full(t.size, spec.flaps_deg)
    ch["t"] = ch["t"] + spec.start_time
    if "gps_time" in ch:
        ch["gps_time"] = ch["gps_time"] + spec.start_time
    return ch


def simulate_maneuvers(specs: list[ManeuverSpec], config: SimulationConfig
                       ) -> list[tuple[SimulatedManeuver, TruthFunction]]:
    """Fly and record `specs`; returns each maneuver with its ``truth_at(t_local)`` function
    (local time [s] from the maneuver's first sample to the true flight,
    :class:`~flowangles.simulation.sensors.TrueSample`).

    Maneuvers with the same integration step and similar durations (by the minute) form one
    batch integrated together. Raises ValueError if two specs share a name or a maneuver
    cannot be trimmed.
    """
    if not specs:
        return []
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ValueError(f"maneuver names must be unique, got {names}")
    groups: dict[tuple[float, int], list[int]] = {}
    for i, s in enumerate(specs):
        dt = config.windbox_dt_integration if s.kind == "windbox" else config.dt_integration
        groups.setdefault((dt, int(np.ceil(s.duration / 60.0))), []).append(i)
    out: list[Any] = [None] * len(specs)
    for (dt, _), members in groups.items():
        batch = prepare_batch([specs[i] for i in members], config, dt)
        integrate_batch(batch, config)
        for j, i in enumerate(members):
            truth_at = truth_function(batch, j, config)
            spec = specs[i]
            ch = _recorded(truth_at, spec, config)
            s0 = truth_at(np.zeros(1))
            out[i] = (SimulatedManeuver(spec, ch, _maneuver_truth(spec, batch, j, s0, ch)),
                      truth_at)
    return out


def _maneuver_truth(spec: ManeuverSpec, batch: ManeuverBatch, j: int, s0: TrueSample,
                    ch: dict[str, NDArray]) -> dict[str, Any]:
    """The truth of maneuver `j` of `batch` for ``truth.json`` (`s0`: its first sample)."""
    x0 = s0.x[0]
    return {"name": spec.name, "kind": spec.kind, "file": f"{spec.name}.csv",
            "start_time": spec.start_time, "duration": spec.duration,
            "t_first": float(ch["t"][0]), "t_last": float(ch["t"][-1]), "samples": ch["t"].size,
            "kias": spec.kias, "pressure_altitude_ft": spec.pressure_altitude_ft,
            "flaps_deg": spec.flaps_deg, "h_m": float(batch.trim_refs[j, 1]),
            "vtas": float(batch.trim_refs[j, 0]), "mach": float(s0.mach[0]),
            "mach_range_recorded": [float(ch["mach"].min()), float(ch["mach"].max())],
            "alpha_trim": float(s0.alpha[0]), "wind_ned": spec.wind_ned,
            "wind_speed": spec.wind_speed, "wind_from_deg": spec.wind_from_deg,
            "trim_controls": batch.base[j, :4], "x0": x0, "v_air0": s0.v_air[0],
            "x0_fpr": np.r_[s0.v_air[0], x0[6:9], x0[11]], "program": dict(spec.params)}


def build_campaign(config: SimulationConfig | None = None,
                   specs: list[ManeuverSpec] | None = None) -> Campaign:
    """Simulate the whole campaign in memory (maneuvers, flyby log, site, photos, truth).

    `config` defaults to ``SimulationConfig()``, `specs` to ``default_campaign(config)``.
    Deterministic for a seed.
    """
    config = config or SimulationConfig()
    specs = default_campaign(config) if specs is None else list(specs)
    flown = simulate_maneuvers(specs, config)
    photos: list[PhotoTruth] = []
    passes = []
    for m, truth_at in flown:
        if m.spec.kind == "flyby":
            shots = pass_photos(m.spec, truth_at, config)
            photos += shots
            m.truth["photos"] = [p.file for p in shots]
            passes.append(m)
    log = flyby_log_channels([p.channels for p in passes])
    cams = tower_cameras(config)
    return Campaign(config, tuple(m for m, _ in flown), log, site_document(config, cams), cams,
                    tuple(photos))


def photo_truth(campaign: Campaign) -> list[PhotoTruth]:
    """For each photograph: the true aircraft position and attitude (runway frame) at the
    photo time and the true height of the reference station above the runway."""
    return list(campaign.photos)
