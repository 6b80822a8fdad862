"""The extra terms of :class:`~flowangles.diagnosis.effect_models.EffectModel` on top of the
flight-path reconstruction model's outputs, with their sensitivities (see the table of
:mod:`flowangles.diagnosis.effect_models`).

``P`` is the pressure part ``y - bias`` of a flow-angle channel (Eq. 4), ``G`` its gain
``K pdyn(t - tau_q) / (pi/180)`` [Pa/rad] (``f`` for vanes). The terms are first order in
their parameters; the base-parameter sensitivities through ``P``, ``K`` and ``tau_q`` are
included, the state dependence of ``omega x e`` (second order) is not. The lag is the
recorder's digital filter ``y_k = a y_(k-1) + (1 - a) u_k``, ``a = exp(-dt/T)``, started in
steady state; below ``T = 1e-4 s`` it is the identity with the sensitivity of its limit,
``-du/dt``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from flowangles.model.delays import DelayOperator
from flowangles.model.fpr_layout import delay_name
from flowangles.model.probe import DEG

__all__ = ["EXTRA_CHANNELS", "EXTRA_PREFIXES", "GAIN", "BIAS", "Jac", "apply_terms",
           "lag_filter"]

ANGLE = {"pda": "alpha", "pdb": "beta", "alpha": "alpha", "beta": "beta"}
GAIN = {"pda": "K_alpha", "pdb": "K_beta", "alpha": "f_alpha", "beta": "f_beta"}
BIAS = {"pda": "bias_pda", "pdb": "bias_pdb", "alpha": "bias_alpha", "beta": "bias_beta"}
LAG_MIN = 1e-4


def lag_filter(u: np.ndarray, tc: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """First-order lag of the samples `u` (first axis) and its derivative w.r.t. `tc`.

    ``y_k = a y_(k-1) + (1 - a) u_k``, ``a = exp(-dt/tc)``, ``y_(-1) = u_0`` (steady state).
    For ``tc < 1e-4 s``: ``y = u`` and ``dy/dtc = -du/dt`` (the continuous limit).

    Parameters
    ----------
    u : ndarray (n, ...)
    tc : float
        Time constant [s] (>= 0).
    dt : float
        Sample interval [s].
    """
    u = np.asarray(u, dtype=float)
    if tc < LAG_MIN:
        return u.copy(), -np.gradient(u, dt, axis=0) if u.shape[0] > 1 else np.zeros_like(u)
    a = np.exp(-dt / tc)
    zi = np.expand_dims(a * u[0], 0)
    y, _ = lfilter([1.0 - a], [1.0, -a], u, axis=0, zi=zi)
    prev = np.concatenate([u[:1], y[:-1]], axis=0)
    da = a * dt / tc**2
    g, _ = lfilter([1.0], [1.0, -a], da * (prev - u), axis=0, zi=np.zeros_like(zi))
    return y, g


class Jac:
    """Mutable shared/local sensitivities with per-channel operations."""

    def __init__(self, shared, local, segments):
        self.shared, self.local, self.segments = shared, local, segments

    def scale(self, j: int, f: np.ndarray) -> None:
        self.shared[:, j, :] *= f[:, None]
        for (a, b), blk in zip(self.segments, self.local, strict=True):
            blk[:, j, :] *= f[a:b, None]

    def add_channel(self, j: int, f: np.ndarray) -> None:
        """Add ``f * (sensitivities of channel j)`` (f per sample) to channel j."""
        self.scale(j, 1.0 + f)

    def filter(self, j: int, fn) -> None:
        for a, b in self.segments:
            self.shared[a:b, j, :] = fn(self.shared[a:b, j, :], a, b)
        for (a, b), blk in zip(self.segments, self.local, strict=True):
            blk[:, j, :] = fn(blk[:, j, :], a, b)


EXTRA_CHANNELS = {f"bias_{c}" for c in ("phi", "theta", "vtas", "pda", "pdb", "alpha", "beta")}
EXTRA_PREFIXES = ("lag_", "upwash_", "mach_slope_", "misalignment_", "lever_arm_",
                   "dp_noseboom", "scale_vtas")


@dataclass(frozen=True)
class _Flow:
    """The flow-angle channels of an evaluation: their pressure parts ``P`` and gains ``G``
    (Eq. 4), the delayed pdyn and its tau_q derivative (None without tau_q)."""

    channels: list
    P: dict
    G: dict
    pdyn: np.ndarray
    dpdyn: np.ndarray | None


@dataclass(frozen=True)
class _Sums:
    """What the terms add: the output change per channel, the terms' own columns and the
    shared ones they change (column, channel, values), and the cross-channel sensitivities."""

    dy: dict
    owncols: list
    kcols: list
    deferred: list


def apply_terms(model, base, tb, v: dict, y, jac: Jac) -> None:
    """Add the extra terms of the spec to `y` and `jac` in place (see the module table)."""
    d, outs = model.data, model.outputs
    col = model.column
    ex = model.extra
    if not ex and not any(model.at):
        return
    pdyn, dpdyn = base.pdyn, None          # pdyn(t - tau_q) and its tau_q derivative
    if "tau_q" in base.shared:
        op_q = DelayOperator(base.t, v["tau_q"], base.starts)
        pdyn, dpdyn = op_q.apply(base.pdyn), op_q.derivative(base.pdyn)
    flow = [c for c in ("pda", "pdb", "alpha", "beta") if c in outs]
    P, G = {}, {}
    for c in flow:
        j = outs.index(c)
        P[c] = y[:, j] - v.get(BIAS[c], 0.0)
        G[c] = v[GAIN[c]] * pdyn / DEG if c in ("pda", "pdb") else np.full(len(y), v[GAIN[c]])
    dy = {c: np.zeros(len(y)) for c in outs}
    gain = {c: np.zeros(len(y)) for c in outs}          # multiplicative factors on P
    owncols: list[tuple[int, int, np.ndarray]] = []     # (column, channel, values)
    kcols: list[tuple[int, int, np.ndarray]] = []
    deferred: list = []                                 # cross-channel sensitivities
    for c in flow:
        j, kc = outs.index(c), col(GAIN[c])
        if f"upwash_{c}" in ex:
            gain[c] += v[f"upwash_{c}"]
            owncols.append((col(f"upwash_{c}"), j, P[c]))
        if f"mach_slope_{c}" in ex:
            w = (d.mach - np.nanmean(d.mach)) / v[GAIN[c]]
            k = v[f"mach_slope_{c}"]
            gain[c] += k * w
            owncols.append((col(f"mach_slope_{c}"), j, w * P[c]))
            kcols.append((kc, j, -k * w / v[GAIN[c]] * P[c]))
        if "dp_noseboom" in ex and c in ("pda", "pdb"):
            gain[c] += v["dp_noseboom"] / pdyn
            owncols.append((col("dp_noseboom"), j, P[c] / pdyn))
            if dpdyn is not None:  # P / pdyn does not depend on tau_q
                kcols.append((col("tau_q"), j, -v["dp_noseboom"] * P[c] * dpdyn / pdyn**2))
        if f"misalignment_{c}" in ex:
            mis = v[f"misalignment_{c}"]
            dy[c] += G[c] * mis
            owncols.append((col(f"misalignment_{c}"), j, G[c]))
            kcols.append((kc, j, G[c] / v[GAIN[c]] * mis))
            if dpdyn is not None and c in ("pda", "pdb"):
                kcols.append((col("tau_q"), j, G[c] * mis * dpdyn / pdyn))
    fl, sums = _Flow(flow, P, G, pdyn, dpdyn), _Sums(dy, owncols, kcols, deferred)
    if "misalignment_roll" in ex and len(flow) == 2:
        _roll_terms(model, v, fl, sums, jac)
    levers = [p for p in ("lever_arm_x", "lever_arm_y", "lever_arm_z") if p in ex]
    if levers and flow:
        _lever_terms(model, (base, tb), v, levers, fl, sums)
    for c in ("phi", "theta", "vtas", "pda", "pdb", "alpha", "beta"):
        if f"bias_{c}" in ex and c in outs:
            dy[c] += v[f"bias_{c}"]
            owncols.append((col(f"bias_{c}"), outs.index(c), np.ones(len(y))))
    shifts = []                                         # (segment, block column, channel)
    for seg, ps in enumerate(model.at):                 # zero shifts: local columns
        a, b = d.segments[seg]
        nl = jac.local[seg].shape[2] - len(ps)
        for k, p in enumerate(ps):
            c = p[5:].split("@")[0]
            dy[c][a:b] += v[p]
            shifts.append((seg, nl + k, outs.index(c)))
    if "scale_vtas" in ex and "vtas" in outs:
        j = outs.index("vtas")
        gain["vtas"] += v["scale_vtas"]
        owncols.append((col("scale_vtas"), j, y[:, j].copy()))
    for c in outs:
        j = outs.index(c)
        if np.any(gain[c]):
            bcol = col(BIAS[c]) if BIAS.get(c) in model.names else None
            keep = None if bcol is None else jac.shared[:, j, bcol].copy()
            y[:, j] += gain[c] * (y[:, j] - v.get(BIAS.get(c, ""), 0.0))
            jac.add_channel(j, gain[c])
            if bcol is not None:
                jac.shared[:, j, bcol] = keep
        y[:, j] += dy[c]
    for dst, f, shared, local in deferred:
        jac.shared[:, dst, :] += f * shared
        for blk, sblk in zip(jac.local, local, strict=True):
            blk[:, dst, :] += f * sblk
    for ci, j, vals in kcols:
        jac.shared[:, j, ci] += vals
    for ci, j, vals in owncols:
        jac.shared[:, j, ci] += vals
    for seg, k, j in shifts:
        jac.local[seg][:, j, k] += 1.0
    for c in outs:
        if f"lag_{c}" in ex:
            _lag_channel(model, outs.index(c), v[f"lag_{c}"], col(f"lag_{c}"), y, jac)


def _lag_channel(model, j, tc, ci, y, jac) -> None:
    own = np.zeros(len(y))
    for a, b in model.segments:
        dt = model._dt[a]
        y[a:b, j], own[a:b] = lag_filter(y[a:b, j], tc, dt)
    if tc >= LAG_MIN:
        jac.filter(j, lambda x, a, b: lag_filter(x, tc, model._dt[a])[0])
    jac.shared[:, j, ci] = own


def _roll_terms(model, v, fl: _Flow, sums: _Sums, jac) -> None:
    """Probe rolled by ``phi`` about its axis: ``alpha_m = alpha + phi beta``, ``beta_m =
    beta - phi alpha``, i.e. ``pda += phi (G_a / G_b) P_b`` and ``pdb -= phi (G_b / G_a) P_a``
    (the gain ratio is that of K, or of f for vanes)."""
    flow, P = fl.channels, fl.P
    dy, owncols, kcols, deferred = sums.dy, sums.owncols, sums.kcols, sums.deferred
    a, b = flow
    ja, jb = model.outputs.index(a), model.outputs.index(b)
    phi = v["misalignment_roll"]
    ka, kb = v[GAIN[a]], v[GAIN[b]]
    ci = model.column("misalignment_roll")
    base_a = (jac.shared[:, ja, :].copy(), [blk[:, ja, :].copy() for blk in jac.local])
    base_b = (jac.shared[:, jb, :].copy(), [blk[:, jb, :].copy() for blk in jac.local])
    for dst, src, sign, ratio, bias in ((ja, base_b, 1.0, ka / kb, BIAS[b]),
                                        (jb, base_a, -1.0, kb / ka, BIAS[a])):
        f = sign * phi * ratio
        shared = src[0]
        if bias in model.names:
            shared[:, model.column(bias)] = 0.0
        deferred.append((dst, f, shared, src[1]))
    dy[a] += phi * ka / kb * P[b]
    dy[b] -= phi * kb / ka * P[a]
    owncols += [(ci, ja, ka / kb * P[b]), (ci, jb, -kb / ka * P[a])]
    kcols += [(model.column(GAIN[a]), ja, phi / kb * P[b]),
              (model.column(GAIN[b]), ja, -phi * ka / kb**2 * P[b]),
              (model.column(GAIN[b]), jb, -phi / ka * P[a]),
              (model.column(GAIN[a]), jb, phi * kb / ka**2 * P[a])]


def _lever_terms(model, at: tuple, v, levers, fl: _Flow, sums: _Sums) -> None:
    """Angle change at the probe from a position error ``e`` (declared - true): the model's
    probe velocity ``V + omega x (r - e)``, first order in ``e`` and linear in the rates
    ``omega = (omega_m - b) / (1 + s)`` (their scale factors and biases enter through it);
    `at` the FprModel and its parameter vector."""
    base, tb = at
    flow, G, pdyn, dpdyn = fl.channels, fl.G, fl.pdyn, fl.dpdyn
    dy, owncols, kcols = sums.dy, sums.owncols, sums.kcols
    rec = base.reconstructed(tb)
    d = model.data
    omega = np.stack([np.concatenate([ch[c] for _, ch in d.maneuvers]) for c in "pqr"], 1)
    for i, c in enumerate("pqr"):
        omega[:, i] = (omega[:, i] - v.get(f"bias_{c}", 0.0)) / (1.0 + v.get(f"scale_{c}", 0.0))
    al, be, speed = rec["alpha"], rec["beta"], rec["vtas"]
    u, vv, w = (speed * np.cos(al) * np.cos(be), speed * np.sin(be),
                speed * np.sin(al) * np.cos(be))
    uw2 = u * u + w * w
    # -omega x e_axis per unit rate: {axis: {rate index: (du, dv, dw) coefficients}}
    unit = {"lever_arm_x": {1: (0, 0, 1), 2: (0, -1, 0)},
            "lever_arm_y": {0: (0, 0, -1), 2: (1, 0, 0)},
            "lever_arm_z": {0: (0, 1, 0), 1: (-1, 0, 0)}}

    def angle(c, du, dv, dw):
        if ANGLE[c] == "alpha":
            return (u * dw - w * du) / uw2
        return (dv * uw2 - vv * (u * du + w * dw)) / (speed**2 * np.sqrt(uw2))

    for c in flow:
        j = model.outputs.index(c)
        tau = delay_name(c, model.outputs)
        op = DelayOperator(base.t, v[tau], base.starts) if tau in base.shared else None
        per_rate = np.zeros((3, len(u)))   # d(angle change) / d omega_i, summed over axes
        total, raw = np.zeros(len(u)), np.zeros(len(u))
        for name in levers:
            basis = {i: angle(c, *coef) for i, coef in unit[name].items()}
            da = sum(omega[:, i] * b for i, b in basis.items())
            for i, b in basis.items():
                per_rate[i] += v[name] * b
            raw += v[name] * da
            if op is not None:
                da = op.apply(da)
            owncols.append((model.column(name), j, G[c] * da))
            total += v[name] * da
        if op is not None:  # the angle change is delayed with the angle
            kcols.append((model.column(tau), j, G[c] * op.derivative(raw)))
            per_rate = op.apply(per_rate.T).T
        for i, rate in enumerate("pqr"):
            k = 1.0 / (1.0 + v.get(f"scale_{rate}", 0.0))   # d omega / d bias = -k
            if f"bias_{rate}" in model.names:
                kcols.append((model.column(f"bias_{rate}"), j, -G[c] * per_rate[i] * k))
            if f"scale_{rate}" in model.names:              # d omega / d s = -k omega
                kcols.append((model.column(f"scale_{rate}"), j,
                              -G[c] * per_rate[i] * k * omega[:, i]))
        dy[c] += G[c] * total
        kcols.append((model.column(GAIN[c]), j, G[c] / v[GAIN[c]] * total))
        if dpdyn is not None and c in ("pda", "pdb"):
            kcols.append((model.column("tau_q"), j, G[c] * total * dpdyn / pdyn))
