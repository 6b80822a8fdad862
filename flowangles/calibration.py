"""Flow-angle calibration of many maneuvers at once (paper Eq. 4-10): the estimator-level entry.

:func:`calibrate` takes in-memory channel arrays per maneuver (contract names, SI units) and a
:class:`CalibrationConfig` (aircraft geometry, start values, which parameters to estimate) and
returns a :class:`CalibrationResult` whose :meth:`~CalibrationResult.to_estimates_json` is the
contract's ``estimates.json``. No files are read or written here.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from flowangles.fpr_model import _CORE, _NEEDS, INPUTS, OUTPUTS, FprModel, unit_of
from flowangles.output_error import OutputErrorResult, estimate_output_error

__all__ = ["DEFAULT_PROBE", "DEFAULT_VANE", "CalibrationConfig", "CalibrationResult",
           "calibrate", "synthetic_campaign"]

DEFAULT_PROBE = ("K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha", "tau_beta", "tau_q",
                 "bias_ax", "bias_ay", "bias_az")
DEFAULT_VANE = ("f_alpha", "f_beta", "bias_alpha", "bias_beta", "tau_alpha", "tau_beta",
                "bias_ax", "bias_ay", "bias_az")
_DEFAULT_BOUNDS = {"K_": (1e-3, 1.0), "tau_": (-0.5, 0.5), "f_": (0.2, 5.0)}


@dataclass(frozen=True)
class CalibrationConfig:
    """Options of :func:`calibrate`.

    Attributes
    ----------
    probe_position_m : tuple of 3 float
        Five-hole probe tip (or vanes) relative to the c.g., body axes [m].
    imu_position_m : tuple of 3 float
        Accelerometer position relative to the c.g. [m].
    gps_antenna_m : tuple of 3 float, optional
        GPS antenna position [m]; needed when GPS velocities are outputs.
    k_alpha_per_deg, k_beta_per_deg : float
        Manufacturer's sensitivities [1/deg]: start values of ``K_alpha``, ``K_beta``.
    estimate : tuple of str, optional
        Parameters to estimate (contract names); default :data:`DEFAULT_PROBE` when ``pda`` and
        ``pdb`` are recorded, else :data:`DEFAULT_VANE`. Initial conditions of every maneuver
        (and its wind, with GPS outputs) are always estimated.
    start : mapping of str to float
        Start values of shared parameters (held ones keep them).
    bounds : mapping of str to (float, float)
        Bounds per parameter; defaults: K in [0.001, 1], tau in [-0.5, 0.5] s, f in [0.2, 5].
    outputs : tuple of str, optional
        Output channels to fit; default every recorded one of ``pda, pdb, vtas, phi, theta,
        psi, h, gps_vn, gps_ve, gps_vd`` (``alpha``, ``beta`` instead of ``pda``, ``pdb`` in
        the vane variant).
    still_air : bool
        Hold the wind at zero instead of estimating it per maneuver (GPS outputs only).
    delay_method : {"cubic", "linear"}
        Interpolation of delayed outputs.
    delay_margin_s : float
        Channels with a delay are not fitted within this time of a maneuver's start and end
        [s]; the bounds of every ``tau`` must lie within it.
    pdyn_smoothing_s : float
        Savitzky-Golay smoothing of the recorded ``pdyn`` before Eq. 5 [s] (0: none).
    pst_nb_position_error : tuple of 3 float, optional
        Position error of the noseboom static pressure, ``dp = c0 + c1 V + c2 V^2`` [Pa] with
        V the calibrated airspeed [m/s] (``position_error.json``'s ``noseboom``
        coefficients). Given, the recorded ``pdyn = ptot - pst_nb`` is corrected to
        ``pdyn + dp`` before Eq. 5 (V from the recorded ``pdyn``); otherwise it is used as is
        and K absorbs the error (about ``dp / pdyn``, 1-2 %).
    colored : bool
        Correct ``std`` for coloured residuals (Morelli & Klein).
    max_iter : int
        Gauss-Newton iterations at most.
    min_duration_s : float
        Shortest maneuver accepted [s].
    """

    probe_position_m: tuple
    imu_position_m: tuple = (0.0, 0.0, 0.0)
    gps_antenna_m: tuple | None = None
    k_alpha_per_deg: float = 0.079
    k_beta_per_deg: float = 0.079
    estimate: tuple | None = None
    start: Mapping = field(default_factory=dict)
    bounds: Mapping = field(default_factory=dict)
    outputs: tuple | None = None
    still_air: bool = False
    delay_method: str = "cubic"
    delay_margin_s: float = 0.5
    pdyn_smoothing_s: float = 1.0
    pst_nb_position_error: tuple | None = None
    colored: bool = True
    max_iter: int = 50
    min_duration_s: float = 5.0


@dataclass(frozen=True)
class CalibrationResult:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    estimation : OutputErrorResult
        The estimator's result over all parameters (shared and per maneuver).
    estimated : tuple of str
        Shared parameters that were estimated.
    maneuver_names, outputs : tuple of str
    t : ndarray (N,)
        Concatenated sample times [s].
    segments : tuple of (int, int)
        Rows of each maneuver.
    measured : ndarray (N, m)
        Measured outputs (NaN where not recorded).
    manufacturer : dict
        Manufacturer's ``K_alpha``, ``K_beta`` [1/deg] for comparison.
    """

    estimation: OutputErrorResult
    estimated: tuple
    maneuver_names: tuple
    outputs: tuple
    t: np.ndarray
    segments: tuple
    measured: np.ndarray
    manufacturer: dict

    @property
    def success(self) -> bool:
        return self.estimation.success

    @property
    def message(self) -> str:
        return self.estimation.message

    def _index(self, name: str) -> int:
        try:
            return self.estimation.names.index(name)
        except ValueError:
            raise ValueError(f"name must be a parameter of the result, got {name!r}") from None

    def value(self, name: str) -> float:
        """Estimate of a parameter (``K_alpha``, or ``u0[maneuver]``)."""
        return float(self.estimation.params[self._index(name)])

    def std(self, name: str) -> float:
        """Standard deviation (corrected for coloured residuals) of a parameter."""
        return float(self.estimation.std[self._index(name)])

    def to_estimates_json(self) -> dict:
        """The contract's ``estimates.json`` content (parameters, per-maneuver states, fit)."""
        est = self.estimation

        def entry(i):
            d = {"value": float(est.params[i]), "std": _num(est.std[i]),
                 "std_cr": _num(est.std_cr[i]), "unit": unit_of(est.names[i].split("[")[0])}
            if est.at_bound[i]:
                d["at_bound"] = True
            return d

        params = {n: entry(self._index(n)) for n in self.estimated}
        maneuvers = []
        for m in self.maneuver_names:
            sfx = f"[{m}]"
            maneuvers.append({"name": m, "parameters": {
                n[: -len(sfx)]: entry(i) for i, n in enumerate(est.names)
                if n.endswith(sfx) and est.free[i]}})
        fit = {
            "cost": float(est.cost), "iterations": est.iterations, "success": est.success,
            "message": est.message, "samples": int(self.t.size),
            "residual_rms": {c: float(v) for c, v in zip(self.outputs, est.rms, strict=True)},
            "theil_u": {c: float(v) for c, v in zip(self.outputs, est.theil, strict=True)},
            "residual_variance": {c: float(v) for c, v in zip(self.outputs, est.R, strict=True)},
            "high_correlations": [{"a": a, "b": b, "rho": r} for a, b, r in
                                  est.high_correlations],
        }
        return {"parameters": params, "maneuvers": maneuvers, "fit": fit,
                "manufacturer": dict(self.manufacturer)}


def _num(x) -> float | None:
    return float(x) if np.isfinite(x) else None


def _check_maneuver(name: str, ch: Mapping, needed: Sequence[str], min_duration: float) -> dict:
    if "t" not in ch:
        raise ValueError(f"maneuver {name!r} lacks channel 't' (time), needed by calibrate")
    t = np.asarray(ch["t"], dtype=float)
    if t.ndim != 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"maneuver {name!r}: channel 't' must be finite and strictly increasing")
    if t.size < 20 or t[-1] - t[0] < min_duration:
        raise ValueError(f"maneuver {name!r} is too short: {t.size} samples over "
                         f"{t[-1] - t[0]:.2f} s (need >= 20 samples and {min_duration:g} s)")
    out = {}
    for c, v in ch.items():
        a = np.asarray(v, dtype=float)
        if a.shape != t.shape:
            raise ValueError(f"maneuver {name!r}: channel {c!r} has shape {a.shape}, "
                             f"expected {t.shape} like 't'")
        out[c] = a
    for c in needed:
        if c not in out:
            raise ValueError(f"maneuver {name!r} lacks channel {c!r}, needed by calibrate "
                             "(flight-path reconstruction)")
        if not np.all(np.isfinite(out[c])):
            raise ValueError(f"maneuver {name!r}: channel {c!r} has non-finite samples")
    if "vtas" not in out and not all(f"gps_v{x}" in out for x in "ned"):
        raise ValueError(f"maneuver {name!r} needs 'vtas' or 'gps_vn', 'gps_ve', 'gps_vd' "
                         "for the start value of the airspeed")
    return out


def _correct_pdyn(name: str, ch: dict, coeffs) -> dict:
    """``pdyn + dp(vcas)``: undo the noseboom static position error in ``ptot - pst_nb``."""
    from flyby.airdata import cas_from_impact_pressure

    c = np.asarray(coeffs, dtype=float)
    if c.shape != (3,) or not np.all(np.isfinite(c)):
        raise ValueError(f"pst_nb_position_error must be 3 finite coefficients, got {coeffs!r}")
    if "pdyn" not in ch:
        return ch
    if np.any(ch["pdyn"] <= 0):
        raise ValueError(f"maneuver {name!r}: channel 'pdyn' must be positive for the position "
                         "error correction")
    v = cas_from_impact_pressure(ch["pdyn"])
    return {**ch, "pdyn": ch["pdyn"] + c[0] + c[1] * v + c[2] * v**2}


def _vector3(name: str, v) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers [m], got {v!r}")
    return a


def calibrate(maneuvers, config: CalibrationConfig) -> CalibrationResult:
    """Calibrate the probe (or vanes) from several maneuvers by the output error method.

    Parameters
    ----------
    maneuvers : mapping of str to mapping, or sequence of mappings
        Per maneuver, its channels: contract names to 1-D arrays [SI], ``t`` [s] included;
        at least ``ax, ay, az, p, q, r``, ``vtas`` (or GPS velocities), ``pdyn`` with
        ``pda``/``pdb``. A sequence is named ``m0, m1, ...``.
    config : CalibrationConfig

    Returns
    -------
    CalibrationResult
        ``success=False`` with a message when the estimation did not converge or a parameter
        is not identifiable.
    """
    if not isinstance(config, CalibrationConfig):
        raise ValueError(f"config must be a CalibrationConfig, got {type(config).__name__}")
    if isinstance(maneuvers, Mapping):
        items = list(maneuvers.items())
    else:
        items = [(f"m{i}", m) for i, m in enumerate(maneuvers)]
    if not items:
        raise ValueError("maneuvers must hold at least one maneuver, got none")
    probe = _vector3("probe_position_m", config.probe_position_m)
    imu = _vector3("imu_position_m", config.imu_position_m)
    gps = None if config.gps_antenna_m is None else _vector3("gps_antenna_m", config.gps_antenna_m)
    recorded = set().union(*(set(m) for _, m in items))
    vane = not ({"pda", "pdb"} <= recorded) and {"alpha", "beta"} <= recorded
    if config.outputs is None:
        skip = {"pda", "pdb"} if vane else {"alpha", "beta"}
        outputs = tuple(c for c in OUTPUTS if c in recorded and c not in skip)
        if gps is None:
            outputs = tuple(c for c in outputs if not c.startswith("gps_"))
    else:
        outputs = tuple(config.outputs)
        bad = [c for c in outputs if c not in OUTPUTS]
        if bad or not outputs:
            raise ValueError(f"outputs must be a non-empty subset of {OUTPUTS}, got {outputs!r}")
    if not {"pda", "pdb", "alpha", "beta"} & set(outputs):
        raise ValueError(f"outputs must include pda/pdb or alpha/beta, got {outputs!r}")
    estimate = tuple(config.estimate) if config.estimate is not None else (
        DEFAULT_VANE if vane else DEFAULT_PROBE)
    for p in estimate:
        if p not in _CORE and not (p.startswith("tau_") and p[4:] in OUTPUTS):
            raise ValueError(f"estimate: unknown parameter {p!r}; known: {_CORE} and "
                             f"tau_<channel> for {OUTPUTS}")
        need = _NEEDS.get(p, p[4:] if p.startswith("tau_") else None)
        if need and not set(need.split("|")) & set(outputs):
            raise ValueError(f"estimate: parameter {p!r} needs output channel {need!r}, which "
                             f"is not among the outputs {outputs}")
    needed = list(INPUTS) + (["pdyn"] if {"pda", "pdb"} & set(outputs) else [])
    checked = [(n, _check_maneuver(n, m, needed, config.min_duration_s)) for n, m in items]
    if config.pst_nb_position_error is not None:
        checked = [(n, _correct_pdyn(n, m, config.pst_nb_position_error)) for n, m in checked]
    for c in outputs:
        if not any(c in m for _, m in checked):
            raise ValueError(f"outputs: channel {c!r} is recorded in no maneuver")
    # shared parameters: the estimated ones plus those the outputs need, held at their start
    shared = list(estimate) + [p for p in config.start if p not in estimate and (
        p in _CORE or (p.startswith("tau_") and p[4:] in outputs))]
    for p in _CORE:
        need = _NEEDS.get(p)
        if p not in shared and need and set(need.split("|")) & set(outputs) and \
                not p.startswith("tau_"):
            shared.append(p)
    start = {"K_alpha": config.k_alpha_per_deg, "K_beta": config.k_beta_per_deg,
             **dict(config.start)}
    model = FprModel(checked, outputs, shared, start, probe, imu, gps, config.still_air,
                     config.delay_method, config.delay_margin_s, config.pdyn_smoothing_s)
    free = model.free_default.copy()
    lo, hi = np.full(len(model.names), -np.inf), np.full(len(model.names), np.inf)
    for i, p in enumerate(shared):
        free[i] = p in estimate
        for prefix, (a, b) in _DEFAULT_BOUNDS.items():
            if p.startswith(prefix):
                lo[i], hi[i] = a, b
        if p in config.bounds:
            lo[i], hi[i] = (float(x) for x in config.bounds[p])
    for i, p in enumerate(shared):
        if p.startswith("tau_") and max(abs(lo[i]), abs(hi[i])) > config.delay_margin_s:
            raise ValueError(f"bounds of {p!r} ({lo[i]:g}, {hi[i]:g}) s reach beyond "
                             f"delay_margin_s={config.delay_margin_s:g} s")
    theta0 = np.clip(model.theta0, lo, hi)
    est = estimate_output_error(model, model.z, theta0, names=model.names, free=free,
                                bounds=(lo, hi), colored=config.colored,
                                max_iter=config.max_iter)
    return CalibrationResult(
        estimation=est, estimated=tuple(estimate), maneuver_names=model.maneuver_names,
        outputs=outputs, t=model.t, segments=model.segments, measured=model.z,
        manufacturer={"K_alpha": config.k_alpha_per_deg, "K_beta": config.k_beta_per_deg})


# ----------------------------------------------------------------------------- synthetic data
class _SinSum:
    """Smooth random signal ``c + sum a_k sin(w_k t + p_k)`` with analytic derivatives."""

    def __init__(self, rng, c, amp, f_lo, f_hi, n=4):
        self.c = c
        self.a = amp * rng.uniform(0.3, 1.0, n) / np.sqrt(n)
        self.w = 2 * np.pi * rng.uniform(f_lo, f_hi, n)
        self.p = rng.uniform(0, 2 * np.pi, n)

    def __call__(self, t, d=0):
        arg = np.multiply.outer(t, self.w) + self.p
        trig = (np.sin, np.cos, lambda x: -np.sin(x))[d](arg)
        return (self.c if d == 0 else 0.0) + trig @ (self.a * self.w**d)


def synthetic_campaign(rng: np.random.Generator, n_maneuvers: int = 2, duration_s: float = 30.0,
                       dt: float = 0.02, truth: Mapping | None = None,
                       noise: Mapping | None = None, probe_position_m=(8.6, 0.0, 0.5),
                       gps_antenna_m=None, wind_ned=(0.0, 0.0, 0.0), rho: float = 0.9):
    """Maneuvers with known truth from the kinematic equations (a test fixture, no aerodynamics).

    Smooth random flow angles (about 3 deg), bank and heading are drawn; rates and specific
    forces follow from them exactly; then the recorded channels get the truth's sensor errors
    (``truth``: any of the contract parameters, plus ``tau_q``) and white noise (``noise``:
    standard deviations per channel, inputs included, in SI units).

    Returns
    -------
    maneuvers : dict of str to dict of ndarray
        Channels ``t, ax..az, p..r, pda, pdb, pdyn, vtas, phi, theta, psi, h`` (and
        ``gps_v*`` when ``gps_antenna_m`` is given).
    truth : dict
        The shared parameters used.
    """
    from flowangles.kinematics import (
        cg_specific_force as _cg,
    )
    from flowangles.kinematics import (
        euler_to_quat,
        flow_angles,
        kinematic_rhs,
        quat_rotate,
    )
    from flowangles.probe import DEG

    tr = {"K_alpha": 0.0819, "K_beta": 0.0819, "bias_pda": 131.0, "bias_pdb": 200.0,
          "tau_alpha": 0.13, "tau_beta": 0.13, "tau_q": 0.05, "bias_ax": 0.05,
          "bias_ay": -0.03, "bias_az": 0.08, "bias_p": 0.0, "bias_q": 0.0, "bias_r": 0.0,
          **dict(truth or {})}
    sd = {"pda": 5.0, "pdb": 5.0, "pdyn": 5.0, "vtas": 0.2, "phi": 1e-3, "theta": 1e-3,
          "psi": 1e-3, "h": 0.5, "ax": 0.0, "ay": 0.0, "az": 0.0, "p": 0.0, "q": 0.0,
          "r": 0.0, "gps_vn": 0.05, "gps_ve": 0.05, "gps_vd": 0.05, **dict(noise or {})}
    r_nb = np.asarray(probe_position_m, float)
    out = {}
    for k in range(n_maneuvers):
        t = np.arange(0.0, duration_s + dt / 2, dt)
        sig = {"V": _SinSum(rng, rng.uniform(110, 150), 3.0, 0.02, 0.1),
               "alpha": _SinSum(rng, rng.uniform(0.02, 0.08), 3 * DEG, 0.1, 0.5),
               "beta": _SinSum(rng, 0.0, 3 * DEG, 0.1, 0.5),
               "phi": _SinSum(rng, 0.0, 10 * DEG, 0.03, 0.2),
               "gamma": _SinSum(rng, 0.0, 2 * DEG, 0.02, 0.1),
               "psi": _SinSum(rng, rng.uniform(-np.pi, np.pi), 10 * DEG, 0.01, 0.05)}

        def state(s, d=0, sig=sig):
            v, al, be = sig["V"](s), sig["alpha"](s), sig["beta"](s)
            uvw = np.stack([v * np.cos(al) * np.cos(be), v * np.sin(be),
                            v * np.sin(al) * np.cos(be)], -1)
            eul = [sig["phi"](s, d), sig["alpha"](s, d) + sig["gamma"](s, d), sig["psi"](s, d)]
            return uvw, np.stack(eul, -1)

        def omega(s):
            (_, e), (_, ed) = state(s), state(s, 1)
            sf, cf, st, ct = np.sin(e[..., 0]), np.cos(e[..., 0]), np.sin(e[..., 1]), \
                np.cos(e[..., 1])
            return np.stack([ed[..., 0] - ed[..., 2] * st,
                             ed[..., 1] * cf + ed[..., 2] * sf * ct,
                             -ed[..., 1] * sf + ed[..., 2] * cf * ct], -1)

        def cstep(f, s, h=1e-20):
            return np.imag(f(s + 1j * h)) / h

        def airflow(s):
            vb = state(s)[0] + np.cross(omega(s), r_nb)
            al, be, spd, _ = flow_angles(vb)
            return al, be, 0.5 * rho * spd**2

        uvw, eul = state(t)
        om = omega(t)
        uvw_dot = cstep(lambda s: state(s)[0], t)
        g_body = quat_rotate(euler_to_quat(*eul.T) * np.array([1, -1, -1, -1]),
                             np.array([0.0, 0.0, 9.80665]))
        a_cg = uvw_dot + np.cross(om, uvw) - g_body
        a_imu = _cg(a_cg, om, -cstep(omega, t), np.zeros(3))  # IMU at the c.g.
        # height: fine-grid Simpson of h'
        tf = np.linspace(t[0], t[-1], 4 * (t.size - 1) + 1)
        uf, ef = state(tf)
        hd = kinematic_rhs(np.concatenate([uf, ef, np.zeros((tf.size, 1))], 1),
                           np.zeros((tf.size, 3)), np.zeros((tf.size, 3)))[:, 6]
        hf = np.concatenate([[0.0], np.cumsum((hd[:-2:2] + 4 * hd[1:-1:2] + hd[2::2]) / 6
                                              * (tf[2] - tf[0]))])
        h = rng.uniform(2000, 5000) + hf[::2]
        al_a = airflow(t - tr["tau_alpha"])[0]
        be_b = airflow(t - tr["tau_beta"])[1]
        q_q = airflow(t - tr["tau_q"])[2]
        ch = {"t": t + 100.0 * k}
        n = t.size
        for i, c in enumerate(("ax", "ay", "az")):
            ch[c] = a_imu[:, i] + tr[f"bias_{c}"] + sd[c] * rng.standard_normal(n)
        for i, c in enumerate(("p", "q", "r")):
            ch[c] = om[:, i] + tr[f"bias_{c}"] + sd[c] * rng.standard_normal(n)
        ch["pda"] = tr["K_alpha"] * q_q * al_a / DEG + tr["bias_pda"]
        ch["pdb"] = tr["K_beta"] * q_q * be_b / DEG + tr["bias_pdb"]
        al, be, qd = airflow(t)
        ch["pdyn"], ch["vtas"] = qd, np.sqrt(2 * qd / rho)
        ch["phi"], ch["theta"] = eul[:, 0], eul[:, 1]
        ch["psi"] = np.angle(np.exp(1j * eul[:, 2]))
        ch["h"] = h
        if gps_antenna_m is not None:
            vg = quat_rotate(euler_to_quat(*eul.T), uvw + np.cross(om, gps_antenna_m))
            for i, x in enumerate("ned"):
                ch[f"gps_v{x}"] = vg[:, i] + wind_ned[i]
        for c in ("pda", "pdb", "pdyn", "vtas", "phi", "theta", "psi", "h", "gps_vn",
                  "gps_ve", "gps_vd"):
            if c in ch:
                ch[c] = ch[c] + sd[c] * rng.standard_normal(n)
        out[f"m{k}"] = ch
    return out, tr
