"""The content of ``estimates.json`` (contract) from a calibration result.

:func:`estimates_document` turns a :class:`~flowangles.calibration.calibrator.CalibrationResult`
into::

    {"parameters": {"K_alpha": {"value": 0.0819, "std": 0.0002, "std_cr": 0.00007,
                                "unit": "1/deg"}, ...},
     "maneuvers": [{"name": "dyn_01", "samples": 1501, "mach": 0.36,
                    "parameters": {"u0": {...}, ...}}, ...],
     "fit": {"cost": ..., "iterations": ..., "success": true, "message": "...",
             "samples": ..., "residual_rms": {"pda": ..., ...}, "theil_u": {...},
             "residual_variance": {...}, "high_correlations": [...], "history": [...],
             "std_method": "...", "imu_noise": {"ax": ..., ...},
             "correlation": {"names": [...], "matrix": [[...]]}},
     "manufacturer": {"K_alpha": 0.079, "K_beta": 0.079}}

Only estimated parameters appear (the contract: not estimated means absent). Beside ``std``
(the one to use) and ``std_cr`` (Cramer-Rao) stand the two corrections ``std`` is the larger
of: ``std_residual`` (Morelli-Klein) and ``std_input_noise`` (propagated IMU noise). A sensitivity
per Mach band (``K_alpha_mach1`` ...) carries ``mach`` (mean of its samples), ``mach_range``
(of its samples), ``band`` (its edges, null for open) and ``samples``. With output biases per
maneuver, each maneuver's own stands in its ``parameters`` and the top-level entry is their
mean, marked ``"per_maneuver": true``.
"""

from __future__ import annotations

import numpy as np

from flowangles.calibration.fit_plausibility import fit_problems, fit_warnings
from flowangles.model.fpr_layout import band_of, unit_of

__all__ = ["estimates_document"]


def _num(x) -> float | None:
    return float(x) if np.isfinite(x) else None


def _entry(est, i: int) -> dict:
    d = {"value": float(est.params[i]), "std": _num(est.std[i]), "std_cr": _num(est.std_cr[i]),
         "unit": unit_of(est.names[i])}
    for key, part in (("std_residual", "residual_colour"), ("std_input_noise", "input_noise")):
        if part in est.std_parts:
            d[key] = _num(est.std_parts[part][i])
    if est.at_bound[i]:
        d["at_bound"] = True
    return d


def _band_info(res, name: str) -> dict:
    base, b = band_of(name)
    edges = res.mach_bands
    channel = "pda" if base == "K_alpha" else "pdb"
    j = res.outputs.index(channel)
    idx = np.searchsorted(np.asarray(edges), res.mach, side="right")
    sel = (idx == b) & np.isfinite(res.measured[:, j])
    m = res.mach[sel]
    return {"mach": float(np.mean(m)), "mach_range": [float(m.min()), float(m.max())],
            "band": [None if b == 0 else float(edges[b - 1]),
                     None if b == len(edges) else float(edges[b])],
            "samples": int(sel.sum())}


def _mean_of_local(est, name: str, maneuvers) -> dict | None:
    idx = [est.names.index(f"{name}[{m}]") for m in maneuvers
           if f"{name}[{m}]" in est.names and est.free[est.names.index(f"{name}[{m}]")]]
    if not idx:
        return None
    w = np.full(len(idx), 1.0 / len(idx))
    sub = est.covariance[np.ix_(idx, idx)]
    sub_cr = est.covariance_cr[np.ix_(idx, idx)]
    return {"value": float(np.mean(est.params[idx])), "std": _num(np.sqrt(max(w @ sub @ w, 0))),
            "std_cr": _num(np.sqrt(max(w @ sub_cr @ w, 0))), "unit": unit_of(name),
            "per_maneuver": True, "note": f"mean of the {len(idx)} per-maneuver values"}


def _std_method(est, res) -> str:
    if not est.std_parts:
        return "Cramer-Rao bound (no correction for coloured residuals)"
    if "input_noise" in est.std_parts:
        return ("larger of Morelli-Klein (residual auto- and cross-correlations, per maneuver) "
                "and the propagated IMU noise plus the white residual floor")
    return "Morelli-Klein (residual auto- and cross-correlations, per maneuver)"


def estimates_document(res) -> dict:
    """The ``estimates.json`` document of a CalibrationResult (no provenance)."""
    est = res.estimation
    params = {}
    for n in res.estimated:
        params[n] = _entry(est, est.names.index(n))
        if band_of(n) is not None and res.mach_bands is not None:
            params[n].update(_band_info(res, n))
    for n in res.per_maneuver:
        mean = _mean_of_local(est, n, res.maneuver_names)
        if mean is not None:
            params[n] = mean
    maneuvers = []
    for m, (a, b) in zip(res.maneuver_names, res.segments, strict=True):
        sfx = f"[{m}]"
        mach = res.mach[a:b]
        maneuvers.append({
            "name": m, "samples": int(b - a),
            "mach": _num(np.nanmean(mach)) if np.isfinite(mach).any() else None,
            "parameters": {n[: -len(sfx)]: _entry(est, i) for i, n in enumerate(est.names)
                           if n.endswith(sfx) and est.free[i]}})
    shared = [est.names.index(n) for n in res.estimated]
    corr = est.correlation[np.ix_(shared, shared)]
    problems = fit_problems(res) if est.success else ()
    fit = {
        "cost": float(est.cost), "iterations": est.iterations,
        "success": est.success and not problems,
        "message": est.message if not problems else "; ".join(p.message for p in problems),
        "converged": est.success,
        "problems": [p.to_dict() for p in problems],
        "warnings": [w.to_dict() for w in (fit_warnings(res) if est.success else ())],
        "samples": int(res.t.size),
        "residual_rms": {c: float(v) for c, v in zip(res.outputs, est.rms, strict=True)},
        "theil_u": {c: float(v) for c, v in zip(res.outputs, est.theil, strict=True)},
        "residual_variance": {c: float(v) for c, v in zip(res.outputs, est.R, strict=True)},
        "high_correlations": [{"a": a, "b": b, "rho": r} for a, b, r in est.high_correlations],
        "history": [dict(h) for h in est.history],
        "std_method": _std_method(est, res),
        "imu_noise": None if res.imu_noise is None else dict(res.imu_noise),
        "correlation": {"names": list(res.estimated),
                        "matrix": [[_num(x) for x in row] for row in corr]},
    }
    return {"parameters": params, "maneuvers": maneuvers, "fit": fit,
            "manufacturer": dict(res.manufacturer),
            "observability": [n.to_dict() for n in getattr(res, "observability", ())]}
