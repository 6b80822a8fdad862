"""The parameters of the flight-path reconstruction model: their vector and its start.

Methods of :class:`~flowangles.model.fpr_model.FprModel` (each takes the model first): the
Mach band of each sample and the columns of K's bands (:func:`mach_band_columns`), the names,
offsets, start values and default freedom of the shared and local parameters
(:func:`parameter_layout`, names and defaults from :mod:`flowangles.model.fpr_layout`).
"""

from __future__ import annotations

import numpy as np

from flowangles.model.fpr_layout import (
    OUTPUT_BIASES,
    STATE_PARAMETERS,
    WIND_PARAMETERS,
    band_name,
    band_of,
    default_start,
    initial_guess,
)

__all__ = ["mach_band_columns", "parameter_layout", "start_k"]


def mach_band_columns(model, mach_bands, n: int) -> None:
    """Per-sample band index and the columns of the banded sensitivities."""
    model.k_cols: dict[str, np.ndarray] = {}
    banded = {}
    for name in model.shared:
        b = band_of(name)
        if b is not None:
            banded.setdefault(b[0], {})[b[1]] = model._col[name]
    model.band = np.zeros(n, dtype=int)
    if not banded:
        return
    if mach_bands is None or len(mach_bands) != len(model.segments):
        raise ValueError(f"mach_bands must give the band of every sample of the "
                         f"{len(model.segments)} maneuvers for {sorted(banded)} by Mach")
    model.band = np.concatenate([np.asarray(b, dtype=int) for b in mach_bands])
    if model.band.shape != (n,):
        raise ValueError(f"mach_bands must have one entry per sample ({n}), got "
                         f"{model.band.shape}")
    n_bands = int(model.band.max()) + 1
    for base, cols in banded.items():
        if base in model.shared:
            raise ValueError(f"shared names {base!r} and its Mach bands exclude each other")
        missing = [band_name(base, k) for k in range(n_bands) if k not in cols]
        if missing:
            raise ValueError(f"shared names lack {missing} for samples in those Mach bands")
        model.k_cols[base] = np.array([cols[k] for k in range(n_bands)])


def parameter_layout(model, maneuvers, shared_start, wind: bool, local_biases: tuple) -> None:
    """The parameter vector of `model`: ``local_names`` of each maneuver (initial conditions,
    wind where GPS velocities are fitted and `wind`, `local_biases`), all ``names``, the
    ``offsets`` of each maneuver's locals, the start values ``theta0`` and ``free_default``
    (the output biases of channels a maneuver lacks, and the initial heading and height no
    output of it sees, held)."""
    model.local_biases = local_biases
    model.local_names = []
    for _, ch in maneuvers:
        loc = list(STATE_PARAMETERS)
        if wind and any(f"gps_v{x}" in ch for x in "ned"):
            loc += list(WIND_PARAMETERS)
        loc += list(local_biases)
        model.local_names.append(tuple(loc))
    model.names = tuple(model.shared) + tuple(
        f"{p}[{m}]" for m, loc in zip(model.maneuver_names, model.local_names, strict=True)
        for p in loc)
    model.offsets = np.cumsum([len(model.shared)] + [len(x) for x in model.local_names])
    model.theta0 = np.zeros(len(model.names))
    for i, s in enumerate(model.shared):
        model.theta0[i] = shared_start.get(s, default_start(s))
    k_a = start_k(model, "K_alpha", shared_start)
    k_b = start_k(model, "K_beta", shared_start)
    model.free_default = np.ones(len(model.names), bool)
    for seg, (_, ch) in enumerate(maneuvers):
        biases = {b: shared_start.get(b, 0.0) for b in OUTPUT_BIASES}
        start = {**initial_guess(ch, k_a, k_b, biases), **biases}
        o = model.offsets[seg]
        has = set(ch) & set(model.outputs)
        for k, p in enumerate(model.local_names[seg]):
            model.theta0[o + k] = start[p]
            if p in OUTPUT_BIASES and OUTPUT_BIASES[p] not in has:
                model.free_default[o + k] = False
        # initial conditions that no output of this maneuver sees are held
        if not ({"psi", "gps_vn", "gps_ve"} & has):
            model.free_default[o + 5] = False
        if "h" not in has:
            model.free_default[o + 6] = False


def start_k(model, base: str, start) -> float:
    """Start value of K `base` (``K_alpha``, ``K_beta``): given, the mean of its Mach
    bands' or the manufacturer's 0.079 1/deg."""
    if base in start:
        return float(start[base])
    bands = [v for k, v in start.items() if band_of(k) and band_of(k)[0] == base]
    return float(np.mean(bands)) if bands else 0.079
