"""The output equations of the flight-path reconstruction model and their sensitivities.

Methods of :class:`~flowangles.model.fpr_model.FprModel` (each takes the model first), from
the reconstructed channels (:mod:`flowangles.model.fpr_channels`): ``pda``, ``pdb`` by Eq. 5,
``K * pdyn(t - tau_q) * alpha_nb_deg(t - tau_alpha) + bias``; vane angles
``f * angle(t - tau) + c * cross(t - tau) + bias``; the other outputs delayed (Eq. 9)
(:func:`evaluate_outputs`); the wind and the per-maneuver biases (:func:`local_terms`); the
vanes' own first-order lag, last (:func:`vane_lags`).
"""

from __future__ import annotations

import numpy as np

from flowangles.model.fpr_channels import model_channels
from flowangles.model.fpr_layout import OUTPUT_BIASES, WIND_PARAMETERS
from flowangles.model.jacobian import BlockJacobian
from flowangles.model.probe import DEG, vane_lag

__all__ = ["FD_STEP", "evaluate_outputs", "local_terms", "vane_lags"]

FD_STEP = 1e-7
"""Step of the gyro biases [rad/s] and scale factors [-] in their forward differences."""

_CROSS = {"alpha": ("c_alpha_beta", "beta"), "beta": ("c_beta_alpha", "alpha")}


def _runs(pairs) -> tuple:
    """``(i, c)`` pairs of source and target columns as runs ``(i0, c0, length)`` of
    consecutive ones (one slice assignment per run)."""
    runs: list[list[int]] = []
    for i, c in pairs:
        if runs and runs[-1][0] + runs[-1][2] == i and runs[-1][1] + runs[-1][2] == c:
            runs[-1][2] += 1
        else:
            runs.append([i, c, 1])
    return tuple(tuple(r) for r in runs)


def evaluate_outputs(model, theta: np.ndarray, jacobian: bool, extra: int = 0, out=None,
                     perturbed=None):
    """:meth:`~flowangles.model.fpr_model.FprModel.evaluate` of all segments at once (of one
    maneuver in a part), the Jacobian into `out` (zeros, (N, m, n_shared + extra + n_local))
    when given; the forward differences from `perturbed` (whole-model outputs) when given."""
    val, col = model._value, model._col.get
    per_axis = jacobian and model._accel_scaled
    path, omega, loc = model._states(theta, per_axis)
    src = model._src
    need = {("alpha" if c == "pda" else "beta" if c == "pdb" else src.get(c, c))
            for c in model.outputs}
    need |= {src[x] for c, (p, x) in _CROSS.items() if c in model.outputs and p in model._col}
    base, dbase = model_channels(model, path, omega, need, jacobian,
                                 theta if per_axis else None)
    n, m, ns = model.t.size, len(model.outputs), len(model.shared)
    y = np.zeros((n, m))
    lo = ns + extra  # the first local column
    if jacobian:
        full = out if out is not None else np.zeros(
            (n, m, lo + max(len(x) for x in model.local_names)))
    else:
        full = None
    dshared = full[:, :, :ns] if jacobian else None
    acc_cols = _runs([(k + i, col(f"{p}_a{x}")) for k, p in ((7, "bias"), (10, "scale"))
                      for i, x in enumerate("xyz") if col(f"{p}_a{x}") is not None])

    def put(j, sens):
        """State sensitivities (N, 10 or 13) of output j: initial conditions, accel biases
        (and scale factors), the latter a slice of columns at a time; (N, 3): the initial
        attitude's alone (an Euler angle; `full` is zero elsewhere already)."""
        if sens.shape[1] == 3:
            full[:, j, lo + 3 : lo + 6] = sens
            return
        full[:, j, lo : lo + 7] = sens[:, :7]
        for i, ci, k in acc_cols:
            full[:, j, ci : ci + k] = sens[:, i : i + k]

    ops: dict = {}  # the delay operators by name, and the delayed pdyn

    def op(tau_name):
        if tau_name not in ops:
            ops[tau_name] = (model._delay_operator(tau_name, val(theta, tau_name))
                             if tau_name in model._col else None)
        return ops[tau_name]

    for j, c in enumerate(model.outputs):
        if c in ("pda", "pdb"):
            ang = "alpha" if c == "pda" else "beta"
            kname = f"K_{ang}"
            if kname in model.k_cols:
                k = theta[model.k_cols[kname]][model.band]
            else:
                k = val(theta, kname)
            oa, oq = op(f"tau_{ang}"), op("tau_q")
            a_d = (oa.apply(base[ang]) if oa else base[ang]) / DEG
            if "q_d" not in ops:  # the delayed pdyn of pda and pdb alike
                ops["q_d"] = (oq.apply(model.pdyn), oq.derivative(model.pdyn)) if oq else (
                    model.pdyn, None)
            q_d, dq_d = ops["q_d"]
            y[:, j] = k * q_d * a_d + val(theta, f"bias_{c}")  # Eq. 5
            if jacobian:
                gain = k * q_d / DEG  # (the row scale folded into the delay's weights)
                ds = oa.apply(dbase[ang], gain) if oa else gain[:, None] * dbase[ang]
                put(j, ds)
                if kname in model.k_cols:
                    for b, ci in enumerate(model.k_cols[kname]):
                        dshared[:, j, ci] = np.where(model.band == b, q_d * a_d, 0.0)
                elif col(kname) is not None:
                    dshared[:, j, col(kname)] = q_d * a_d
                if col(f"bias_{c}") is not None:
                    dshared[:, j, col(f"bias_{c}")] = 1.0
                if oa is not None:
                    dshared[:, j, col(f"tau_{ang}")] = k * q_d * oa.derivative(base[ang]) / DEG
                if oq is not None:
                    dshared[:, j, col("tau_q")] += k * a_d * dq_d
            continue
        tau_c, sc = model.delay_names[c], src.get(c, c)
        o = op(tau_c)
        s = o.apply(base[sc]) if o else base[sc]
        scale = val(theta, f"f_{c}", 1.0) if c in ("alpha", "beta") else 1.0
        y[:, j] = scale * s + (val(theta, f"bias_{c}") if c in ("alpha", "beta") else 0.0)
        cross = _CROSS.get(c)
        cc = col(cross[0]) if cross else None
        xc = src[cross[1]] if cross else None
        if cc is not None:  # a side-mounted vane turns with the cross flow, delayed alike
            x = o.apply(base[xc]) if o else base[xc]
            y[:, j] += theta[cc] * x
        if jacobian:
            ds = o.apply(dbase[sc]) if o else dbase[sc]
            if scale != 1.0:
                ds = scale * ds
            if cc is not None:
                ds = ds + theta[cc] * (o.apply(dbase[xc]) if o else dbase[xc])
                dshared[:, j, cc] = x
            put(j, ds)
            if o is not None:
                dshared[:, j, col(tau_c)] = scale * o.derivative(base[sc]) + (
                    theta[cc] * o.derivative(base[xc]) if cc is not None else 0.0)
            if c in ("alpha", "beta"):
                for name, v in ((f"f_{c}", s), (f"bias_{c}", 1.0)):
                    if col(name) is not None:
                        dshared[:, j, col(name)] = v
    local = local_terms(model, y, loc, full, jacobian, lo)
    vane_lags(model, theta, y, full, jacobian)
    if "psi" in model.outputs:  # heading residuals taken the short way round
        j = model.outputs.index("psi")
        ok = np.isfinite(model.z[:, j])
        y[ok, j] += 2 * np.pi * np.round((model.z[ok, j] - y[ok, j]) / (2 * np.pi))
    if not jacobian:
        return y, None
    # gyro biases and scale factors by forward differences (they move the attitude of the
    # whole reconstruction; one evaluation each, the truncation error ~ h y'' / 2 is 1e-7
    # of the derivative at h = 1e-7 rad/s and rounding 1e-9: negligible for Gauss-Newton
    # and the covariance)
    rows = slice(*model.span[2:]) if model._span_of_part else slice(None)
    for name in model.differenced:
        h = FD_STEP
        if perturbed is not None:
            y_h = perturbed()[name][rows]
        else:
            tp = theta.copy()
            tp[col(name)] += h
            y_h = evaluate_outputs(model, tp, False)[0]
        dshared[:, :, col(name)] = (y_h - y) / h
    return y, BlockJacobian(full[:, :, :lo], tuple(local), model.segments, full)


def vane_lags(model, theta, y, full, jacobian) -> None:
    """The vanes' own first-order lag (``lag_alpha``, ``lag_beta``), last: the recorded
    angle is the lagged sensor output, biases and all (a constant passes unchanged)."""
    for c in ("alpha", "beta"):
        ci = model._col.get(f"lag_{c}")
        if ci is None or c not in model.outputs:
            continue
        j, tc = model.outputs.index(c), float(theta[ci])
        for a, b in model.segments:
            dt = float(np.median(np.diff(model.t[a:b])))
            y[a:b, j], own = vane_lag(y[a:b, j], tc, dt)
            if jacobian:
                full[a:b, j, :] = vane_lag(full[a:b, j, :], tc, dt)[0]
                full[a:b, j, ci] = own


def local_terms(model, y, loc, full, jacobian, lo):
    """Add wind and per-maneuver biases to ``y``; the local sensitivity blocks (views of
    `full` from column `lo`, whose initial-condition columns are filled already)."""
    local = []
    for seg, (a, b) in enumerate(model.segments):
        names = model.local_names[seg]
        blk = full[a:b, :, lo : lo + len(names)] if jacobian else None
        for k, name in enumerate(names[7:], start=7):
            if name in WIND_PARAMETERS:
                c = f"gps_v{name[-1]}"
                if c in model.outputs:
                    j = model.outputs.index(c)
                    y[a:b, j] += loc[seg][k]
                    if jacobian:
                        blk[:, j, k] = 1.0
            elif name in OUTPUT_BIASES and OUTPUT_BIASES[name] in model.outputs:
                j = model.outputs.index(OUTPUT_BIASES[name])
                y[a:b, j] += loc[seg][k]
                if jacobian:
                    blk[:, j, k] = 1.0
        local.append(blk)
    return local
