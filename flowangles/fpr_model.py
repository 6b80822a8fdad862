"""Calibration model for many maneuvers: flight-path reconstruction plus probe equations.

Parameter layout: ``[shared calibration parameters, local parameters of maneuver 0, of 1, ...]``.
Local parameters of a maneuver are its initial conditions ``u0, v0, w0`` [m/s], ``phi0,
theta0, psi0`` [rad], ``h0`` [m], and, where GPS velocities are outputs and the air is not
declared still, its constant wind ``wind_n, wind_e, wind_d`` [m/s]. Their sensitivities touch
only the maneuver's samples: the model returns a :class:`~flowangles.output_error.BlockJacobian`.

Outputs (each where recorded): ``pda``, ``pdb`` by Eq. 4/5, ``K * pdyn(t - tau_q) *
alpha_nb_deg(t - tau_alpha) + bias``, with ``pdyn`` the recorded channel; vane angles
``alpha``, ``beta`` as ``f * angle(t - tau) + bias``; ``vtas`` = ``|V|`` at the c.g. (the air
data computer's); ``phi, theta, psi,
h``; ``gps_vn, gps_ve, gps_vd`` = ``R (V + omega x r_gps) + wind``. Any of them may carry a delay
``tau_<channel>``. Inputs: the measured ``ax..az`` and ``p..r`` minus their biases, the
accelerometers corrected from ``imu_position_m`` to the c.g. Sensitivities are analytic except
for the gyro biases (central differences, one extra integration each).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from scipy.signal import savgol_filter

from flowangles.delays import DelayOperator
from flowangles.kinematics import (
    _euler_rate_matrix,
    _skew,
    cg_specific_force,
    euler_to_quat,
    flight_path,
    flow_angles,
    kinematic_integrals,
    quat_rotate,
    quat_to_matrix,
    reconstruction_sensitivities,
    smoothed_derivative,
)
from flowangles.output_error import BlockJacobian
from flowangles.probe import DEG

__all__ = ["INPUTS", "OUTPUTS", "STATE_PARAMETERS", "WIND_PARAMETERS", "FprModel", "unit_of"]

INPUTS = ("ax", "ay", "az", "p", "q", "r")
OUTPUTS = ("pda", "pdb", "alpha", "beta", "vtas", "phi", "theta", "psi", "h",
           "gps_vn", "gps_ve", "gps_vd")
STATE_PARAMETERS = ("u0", "v0", "w0", "phi0", "theta0", "psi0", "h0")
WIND_PARAMETERS = ("wind_n", "wind_e", "wind_d")
_CORE = ("K_alpha", "K_beta", "bias_pda", "bias_pdb", "f_alpha", "f_beta", "bias_alpha",
         "bias_beta", "tau_alpha", "tau_beta", "tau_q", "bias_ax", "bias_ay", "bias_az",
         "bias_p", "bias_q", "bias_r")
_NEEDS = {"K_alpha": "pda", "bias_pda": "pda", "K_beta": "pdb", "bias_pdb": "pdb",
          "f_alpha": "alpha", "bias_alpha": "alpha", "f_beta": "beta", "bias_beta": "beta",
          "tau_q": "pda|pdb", "tau_alpha": "pda|alpha", "tau_beta": "pdb|beta"}
_DEFAULT_START = {"f_alpha": 1.0, "f_beta": 1.0, "K_alpha": 0.079, "K_beta": 0.079}
_UNITS = {"K_": "1/deg", "bias_pd": "Pa", "tau_": "s", "bias_a": "m/s^2", "bias_alpha": "rad",
          "bias_beta": "rad", "bias_": "rad/s", "f_": "-", "wind_": "m/s", "h0": "m",
          "phi0": "rad", "theta0": "rad", "psi0": "rad"}


def unit_of(name: str) -> str:
    """Unit of a parameter name of ``estimates.json`` (``"m/s"`` for initial velocities)."""
    for prefix in ("bias_alpha", "bias_beta", "bias_pd", "bias_a", "K_", "tau_", "bias_", "f_",
                   "wind_", "h0", "phi0", "theta0", "psi0"):
        if name.startswith(prefix):
            return _UNITS[prefix]
    return "m/s"


def _smooth(x: np.ndarray, t: np.ndarray, window_s: float) -> np.ndarray:
    """Savitzky-Golay smoothing (cubic) over ``window_s`` [s]; unchanged for short windows."""
    dt = float(np.median(np.diff(t)))
    win = int(round(window_s / dt)) | 1
    win = min(win, x.size if x.size % 2 else x.size - 1)
    return savgol_filter(x, win, 3) if win >= 5 else x


class FprModel:
    """Flight-path reconstruction model of several maneuvers (callable for the estimator).

    Parameters
    ----------
    maneuvers : sequence of (name, channels)
        ``channels`` maps contract channel names to 1-D arrays [SI], with ``t`` [s].
    outputs : sequence of str
        Output channels to fit (those a maneuver lacks are simply absent there).
    shared : sequence of str
        Shared parameter names (estimated or held), e.g. ``K_alpha``, ``tau_psi``.
    shared_start : mapping of str to float
        Start values of the shared parameters (default 0, and 1 for ``f_*``).
    probe_position_m, imu_position_m : array_like (3,)
        Probe tip and accelerometer position relative to the c.g., body axes [m].
    gps_antenna_m : array_like (3,), optional
        GPS antenna position [m] (required with GPS velocity outputs).
    still_air : bool
        No wind parameters with GPS outputs (wind held at zero).
    delay_method : {"cubic", "linear"}
    delay_margin_s : float
        A channel with a delay parameter is not fitted in the first and last
        ``delay_margin_s`` of each maneuver, where ``t - tau`` would fall outside the record
        (so ``|tau|`` must stay below it).
    pdyn_smoothing_s : float
        Length [s] of the Savitzky-Golay filter (cubic) applied to the recorded ``pdyn``
        before it enters Eq. 5 (0: none). Dynamic pressure varies slowly; its noise would
        otherwise dominate the sensitivity to ``tau_q`` (errors in variables, biasing
        ``tau_q`` towards zero).
    """

    def __init__(self, maneuvers, outputs: Sequence[str], shared: Sequence[str],
                 shared_start: Mapping[str, float], probe_position_m, imu_position_m=(0, 0, 0),
                 gps_antenna_m=None, still_air: bool = False, delay_method: str = "cubic",
                 delay_margin_s: float = 0.5, pdyn_smoothing_s: float = 1.0):
        self.outputs = tuple(outputs)
        self.shared = tuple(shared)
        self.maneuver_names = tuple(name for name, _ in maneuvers)
        self.r_nb = np.asarray(probe_position_m, dtype=float)
        self.r_imu = np.asarray(imu_position_m, dtype=float)
        gps = any(c.startswith("gps_") for c in self.outputs)
        if gps and gps_antenna_m is None:
            raise ValueError("gps_antenna_m is needed with GPS velocity outputs "
                             f"{[c for c in self.outputs if c.startswith('gps_')]}")
        self.r_gps = np.zeros(3) if gps_antenna_m is None else np.asarray(gps_antenna_m, float)
        self.delay_method = delay_method
        lengths = [len(ch["t"]) for _, ch in maneuvers]
        self.starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(int)
        self.segments = tuple((int(a), int(a + n)) for a, n in zip(self.starts, lengths,
                                                                      strict=True))
        self.t = np.concatenate([np.asarray(ch["t"], float) for _, ch in maneuvers])
        cat = {k: np.concatenate([np.asarray(ch[k], float) for _, ch in maneuvers]) for k in INPUTS}
        self.a_imu = np.stack([cat[k] for k in INPUTS[:3]], axis=1)
        self.omega_m = np.stack([cat[k] for k in INPUTS[3:]], axis=1)
        self.omega_dot = np.concatenate([
            smoothed_derivative(self.omega_m[a:b], self.t[a:b]) for a, b in self.segments])
        n = self.t.size
        self.z = np.full((n, len(self.outputs)), np.nan)
        for (a, b), (_, ch) in zip(self.segments, maneuvers, strict=True):
            for j, c in enumerate(self.outputs):
                if c in ch:
                    self.z[a:b, j] = np.asarray(ch[c], float)
        delayed = {"pda": ("tau_alpha", "tau_q"), "pdb": ("tau_beta", "tau_q")}
        for j, c in enumerate(self.outputs):
            if set(delayed.get(c, (f"tau_{c}",))) & set(self.shared):
                for a, b in self.segments:
                    edge = (self.t[a:b] < self.t[a] + delay_margin_s) | (
                        self.t[a:b] > self.t[b - 1] - delay_margin_s)
                    self.z[a:b, j][edge] = np.nan
        need_pdyn = any(c in self.outputs for c in ("pda", "pdb"))
        self.pdyn = np.concatenate([
            _smooth(np.asarray(ch["pdyn"], float), np.asarray(ch["t"], float), pdyn_smoothing_s)
            if need_pdyn else np.zeros(len(ch["t"])) for _, ch in maneuvers])
        # parameter layout
        self.local_names = []
        for _, ch in maneuvers:
            loc = list(STATE_PARAMETERS)
            if gps and not still_air and any(f"gps_v{x}" in ch for x in "ned"):
                loc += list(WIND_PARAMETERS)
            self.local_names.append(tuple(loc))
        self.names = tuple(self.shared) + tuple(
            f"{p}[{m}]" for m, loc in zip(self.maneuver_names, self.local_names, strict=True)
            for p in loc)
        self.offsets = np.cumsum([len(self.shared)] + [len(x) for x in self.local_names])
        self.theta0 = np.zeros(len(self.names))
        for i, s in enumerate(self.shared):
            self.theta0[i] = shared_start.get(s, _DEFAULT_START.get(s, 0.0))
        self.free_default = np.ones(len(self.names), bool)
        for seg, (_, ch) in enumerate(maneuvers):
            start = self._initial_guess(ch)
            o = self.offsets[seg]
            for k, p in enumerate(self.local_names[seg]):
                self.theta0[o + k] = start[p]
            has = set(ch)
            # initial conditions that no output of this maneuver sees are held
            if not ({"psi", "gps_vn", "gps_ve"} & has & set(self.outputs)):
                self.free_default[o + 5] = False
            if "h" not in has or "h" not in self.outputs:
                self.free_default[o + 6] = False
        self._cache_key = None

    # ------------------------------------------------------------------ start values
    def _initial_guess(self, ch) -> dict:
        k_a = self.theta0[self.shared.index("K_alpha")] if "K_alpha" in self.shared else 0.079
        k_b = self.theta0[self.shared.index("K_beta")] if "K_beta" in self.shared else 0.079

        def first(name, default):
            return float(np.mean(np.asarray(ch[name], float)[:5])) if name in ch else default

        speed = first("vtas", np.nan)
        if not np.isfinite(speed):
            gps = [first(f"gps_v{x}", np.nan) for x in "ned"]
            speed = float(np.linalg.norm(gps))
        pdyn = first("pdyn", np.nan)
        if "pda" in ch and pdyn > 0:
            alpha = first("pda", 0.0) / (k_a * pdyn) * DEG
        else:
            alpha = first("alpha", first("theta", 0.05))
        beta = first("pdb", 0.0) / (k_b * pdyn) * DEG if "pdb" in ch and pdyn > 0 else \
            first("beta", 0.0)
        phi, theta = first("phi", 0.0), first("theta", alpha)
        psi = first("psi", np.nan)
        if not np.isfinite(psi):
            psi = float(np.arctan2(first("gps_ve", 0.0), first("gps_vn", 1.0))) - beta
        u, v, w = (speed * np.cos(alpha) * np.cos(beta), speed * np.sin(beta),
                   speed * np.sin(alpha) * np.cos(beta))
        start = {"u0": u, "v0": v, "w0": w, "phi0": phi, "theta0": theta, "psi0": psi,
                 "h0": first("h", 0.0)}
        v_ned = quat_rotate(euler_to_quat(phi, theta, psi), np.array([u, v, w]))
        for i, x in enumerate("ned"):
            start[f"wind_{x}"] = first(f"gps_v{x}", v_ned[i]) - v_ned[i]
        return start

    # ------------------------------------------------------------------ evaluation
    def _integrals(self, b_g):
        key = tuple(np.round(b_g, 15))
        if self._cache_key != key:
            omega = self.omega_m - b_g
            a_cg = cg_specific_force(self.a_imu, omega, self.omega_dot, self.r_imu)
            self._cache = (kinematic_integrals(self.t, a_cg, omega, self.starts), omega)
            self._cache_key = key
        return self._cache

    def _value(self, theta, name, default=0.0):
        return theta[self.shared.index(name)] if name in self.shared else default

    def __call__(self, theta: np.ndarray):
        """Outputs (N, m) and their :class:`BlockJacobian` at ``theta``."""
        y, jac = self.evaluate(theta, jacobian=True)
        return y, jac

    def evaluate(self, theta: np.ndarray, jacobian: bool = True):
        """Model outputs, and (if ``jacobian``) their sensitivities, at ``theta``."""
        theta = np.asarray(theta, dtype=float)
        val = self._value
        b_a = np.array([val(theta, n) for n in ("bias_ax", "bias_ay", "bias_az")])
        b_g = np.array([val(theta, n) for n in ("bias_p", "bias_q", "bias_r")])
        ints, omega = self._integrals(b_g)
        nl = len(self.segments)
        loc = [theta[self.offsets[seg] : self.offsets[seg + 1]] for seg in range(nl)]
        v0 = np.array([x[0:3] for x in loc])
        e0 = np.array([x[3:6] for x in loc])
        h0 = np.array([x[6] for x in loc])
        path = flight_path(ints, v0, e0, h0, bias_a=b_a)
        vnb = path.velocity + np.cross(omega, self.r_nb)
        alpha, beta, _, jf = flow_angles(vnb)
        rmat = quat_to_matrix(path.quaternion)
        vg_body = path.velocity + np.cross(omega, self.r_gps)
        v_gps = np.einsum("nij,nj->ni", rmat, vg_body)
        psi = np.concatenate([np.unwrap(path.euler[a:b, 2]) for a, b in self.segments])
        v_cg = np.linalg.norm(path.velocity, axis=1)
        base = {"alpha": alpha, "beta": beta, "vtas": v_cg, "phi": path.euler[:, 0],
                "theta": path.euler[:, 1], "psi": psi, "h": path.height,
                "gps_vn": v_gps[:, 0], "gps_ve": v_gps[:, 1], "gps_vd": v_gps[:, 2]}
        if jacobian:
            dv, de, dh = reconstruction_sensitivities(path)
            dflow = jf @ dv
            deul = _euler_rate_matrix(path.euler[:, 0], path.euler[:, 1]) @ de
            dgps = rmat @ dv - rmat @ _skew(vg_body) @ de
            dspeed = np.einsum("ni,nij->nj", path.velocity / v_cg[:, None], dv)
            dbase = {"alpha": dflow[:, 0], "beta": dflow[:, 1], "vtas": dspeed,
                     "phi": deul[:, 0], "theta": deul[:, 1], "psi": deul[:, 2], "h": dh,
                     "gps_vn": dgps[:, 0], "gps_ve": dgps[:, 1], "gps_vd": dgps[:, 2]}
        n, m, ns = self.t.size, len(self.outputs), len(self.shared)
        y = np.zeros((n, m))
        dstate = np.zeros((n, m, 10)) if jacobian else None
        dshared = np.zeros((n, m, ns)) if jacobian else None
        dwind = np.zeros((n, m, 3)) if jacobian else None
        ops = {}

        def op(tau_name):
            tau = val(theta, tau_name)
            if tau_name not in self.shared:
                return None
            if tau_name not in ops:
                ops[tau_name] = DelayOperator(self.t, tau, self.starts, self.delay_method)
            return ops[tau_name]

        def col(name):
            return self.shared.index(name) if name in self.shared else None

        for j, c in enumerate(self.outputs):
            if c in ("pda", "pdb"):
                ang, sfx = ("alpha", "alpha") if c == "pda" else ("beta", "beta")
                k, bias = val(theta, f"K_{sfx}"), val(theta, f"bias_{c}")
                oa, oq = op(f"tau_{ang}"), op("tau_q")
                a_d = (oa.apply(base[ang]) if oa else base[ang]) / DEG
                q_d = oq.apply(self.pdyn) if oq else self.pdyn
                y[:, j] = k * q_d * a_d + bias  # Eq. 5
                if jacobian:
                    ds = oa.apply(dbase[ang]) if oa else dbase[ang]
                    dstate[:, j] = (k * q_d / DEG)[:, None] * ds
                    for name, v in ((f"K_{sfx}", q_d * a_d), (f"bias_{c}", 1.0),
                                    (f"tau_{ang}", k * q_d * oa.derivative(base[ang]) / DEG
                                     if oa else None),
                                    ("tau_q", k * a_d * oq.derivative(self.pdyn) if oq else None)):
                        if col(name) is not None and v is not None:
                            dshared[:, j, col(name)] = v
                continue
            o = op(f"tau_{c}")
            s = o.apply(base[c]) if o else base[c]
            scale, offset = 1.0, 0.0
            if c in ("alpha", "beta"):
                scale, offset = val(theta, f"f_{c}", 1.0), val(theta, f"bias_{c}")
            y[:, j] = scale * s + offset
            if c.startswith("gps_"):
                wi = "ned".index(c[-1])
                for seg, (a, b) in enumerate(self.segments):
                    if len(loc[seg]) > 7:
                        y[a:b, j] += loc[seg][7 + wi]
                        if jacobian:
                            dwind[a:b, j, wi] = 1.0
            if jacobian:
                dstate[:, j] = scale * (o.apply(dbase[c]) if o else dbase[c])
                if o is not None:
                    dshared[:, j, col(f"tau_{c}")] = scale * o.derivative(base[c])
                if c in ("alpha", "beta"):
                    for name, v in ((f"f_{c}", s), (f"bias_{c}", 1.0)):
                        if col(name) is not None:
                            dshared[:, j, col(name)] = v
        if "psi" in self.outputs:  # heading residuals taken the short way round
            j = self.outputs.index("psi")
            zj = self.z[:, j]
            ok = np.isfinite(zj)
            y[ok, j] += 2 * np.pi * np.round((zj[ok] - y[ok, j]) / (2 * np.pi))
        if not jacobian:
            return y, None
        for i, name in enumerate(("bias_ax", "bias_ay", "bias_az")):
            if col(name) is not None:
                dshared[:, :, col(name)] = dstate[:, :, 7 + i]
        for name in ("bias_p", "bias_q", "bias_r"):
            if col(name) is not None:
                h = 1e-6
                tp, tm = theta.copy(), theta.copy()
                tp[col(name)] += h
                tm[col(name)] -= h
                dshared[:, :, col(name)] = (self.evaluate(tp, False)[0]
                                            - self.evaluate(tm, False)[0]) / (2 * h)
        self._integrals(b_g)
        local = []
        for seg, (a, b) in enumerate(self.segments):
            blk = dstate[a:b, :, :7]
            if len(self.local_names[seg]) > 7:
                blk = np.concatenate([blk, dwind[a:b]], axis=2)
            local.append(blk)
        return y, BlockJacobian(dshared, tuple(local), self.segments)
