"""The model of the airspeed-and-wind calibration (:mod:`flowangles.windbox.pitot_wind`): residuals
and Jacobians of the corrected pitot airspeed against ``|v_gps - wind|`` (Eq. 11 on pdyn, or
K_V, V_0 on vtas; the lever arms of the GPS antenna and the pitot; the gusts' mean square
across the airspeed) and of the sideslip pseudo-measurement, for a parameter vector of the
shared terms and each maneuver's wind at its knots, with the priors. Arrays in, arrays out.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from flowangles.windbox.airdata_navigation import dcm_body_to_ned, true_airspeed
from flowangles.windbox.pitot_wind_data import PitotWindConfig, PitotWindData

__all__ = ["PRIORS", "PitotWindProblem", "stack_residuals"]

#: Prior (mean, std) of each parameter: wide against what any log determines, there only to
#: keep a straight leg's degenerate problem solvable (its std then shows the degeneracy).
PRIORS = {"C_p0": (0.0, 500.0), "C_p1": (0.0, 0.5), "K_V": (1.0, 0.5), "V_0": (0.0, 10.0),
          "sideslip_offset": (0.0, np.radians(10.0)), "wind": (0.0, 30.0)}


class PitotWindProblem:
    """Residuals and Jacobian of a set of maneuvers for a parameter vector."""

    def __init__(self, data: Sequence[PitotWindData], cfg: PitotWindConfig, offset: bool):
        self.data, self.cfg, self.form = list(data), cfg, data[0].form
        self.use_beta = cfg.sideslip != "none"
        self.gust_var = 0.0
        shared = ["C_p1", "C_p0"] if self.form == "pdyn" else ["K_V", "V_0"]
        if not offset:
            shared.pop()
        if self.use_beta:
            shared.append("sideslip_offset")
        self.names = list(shared)
        self.knots, self.basis = [], []
        for d in data:
            if cfg.wind_drift is None:
                kn = np.array([0.5 * (d.t[0] + d.t[-1])])
                b = np.ones((d.t.size, 1))
            else:
                n = max(2, int(np.ceil((d.t[-1] - d.t[0]) / cfg.wind_knot_s)) + 1)
                kn = np.linspace(d.t[0], d.t[-1], n)
                b = np.stack([np.interp(d.t, kn, np.eye(n)[j]) for j in range(n)], axis=1)
            self.knots.append(kn)
            self.basis.append(b)
            self.names += [f"{d.name}:wind_{x}@{k:.1f}" for k in kn for x in "ne"]
        self.p = len(self.names)
        self.n_shared = len(shared)
        for d in data:
            if d.euler is None and (self.use_beta or any(cfg.gps_antenna_m)
                                    or any(cfg.pitot_position_m)):
                if self.use_beta:
                    raise ValueError(f"maneuver {d.name!r}: sideslip {cfg.sideslip!r} needs "
                                     "phi, theta, psi")
            if cfg.sideslip == "measured" and d.beta is None:
                raise ValueError(f"maneuver {d.name!r}: sideslip 'measured' needs the "
                                 "channel 'beta'")
        self._geometry()

    def _geometry(self) -> None:
        """Per maneuver the body-to-NED matrices and the lever-arm velocity terms."""
        ra = np.asarray(self.cfg.gps_antenna_m, dtype=float)
        rp = np.asarray(self.cfg.pitot_position_m, dtype=float)
        self.dcm, self.vg_pitot = [], []
        for d in self.data:
            if d.euler is None:
                self.dcm.append(None)
                self.vg_pitot.append(d.vg)
                continue
            c = dcm_body_to_ned(d.euler[:, 0], d.euler[:, 1], d.euler[:, 2])
            v = d.vg
            if d.rates is not None:   # GPS at the antenna -> c.g. -> air velocity at the pitot
                v = v + np.einsum("nij,nj->ni", c, np.cross(d.rates, rp - ra))
            self.dcm.append(c)
            self.vg_pitot.append(v)

    def start(self) -> np.ndarray:
        x = np.zeros(self.p)
        if self.form == "vtas":
            x[self.names.index("K_V")] = 1.0
        return x

    def shared(self, x: np.ndarray, name: str, default: float = 0.0) -> float:
        return float(x[self.names.index(name)]) if name in self.names else default

    def airspeed(self, d: PitotWindData, x: np.ndarray):
        """Corrected airspeed [m/s] and its derivatives by the shared parameters."""
        if self.form == "pdyn":
            c0, c1 = self.shared(x, "C_p0"), self.shared(x, "C_p1")
            qc = c0 + (1.0 + c1) * d.pdyn
            if np.any(qc <= 0):
                raise FloatingPointError("corrected dynamic pressure not positive")
            v, dq, *_ = true_airspeed(qc, d.pdyn, None, d.pst, d.oat)
            return v, {"C_p0": dq, "C_p1": dq * d.pdyn}
        kv, v0 = self.shared(x, "K_V", 1.0), self.shared(x, "V_0")
        return kv * d.vtas + v0, {"K_V": d.vtas, "V_0": np.ones_like(d.vtas)}

    def evaluate(self, x: np.ndarray):
        """Residuals (airspeed, sideslip) per maneuver and their Jacobians."""
        out, col = [], self.n_shared
        for i, d in enumerate(self.data):
            b = self.basis[i]
            nk = b.shape[1]
            wk = x[col:col + 2 * nk].reshape(nk, 2)
            w = b @ wk
            va = self.vg_pitot[i] - np.c_[w, np.zeros(len(w))]
            speed = np.linalg.norm(va, axis=1)
            model = np.sqrt(speed**2 + self.gust_var)   # E|va - gust|, the gusts isotropic
            v, dv = self.airspeed(d, x)
            r_v = v - model                                      # measured - modelled
            j_v = np.zeros((d.t.size, self.p))
            for k, der in dv.items():
                if k in self.names:
                    j_v[:, self.names.index(k)] = der
            u = va[:, :2] / model[:, None]                      # d r_v / d w
            for j in range(nk):
                j_v[:, col + 2 * j:col + 2 * j + 2] = b[:, j:j + 1] * u
            r_b = j_b = None
            if self.use_beta:
                cy = self.dcm[i][:, :, 1]                        # body y axis in NED
                vy = np.einsum("ni,ni->n", cy, va)
                s = np.clip(vy / speed, -0.99, 0.99)
                ref = d.beta if self.cfg.sideslip == "measured" else 0.0
                b0 = self.shared(x, "sideslip_offset")
                r_b = np.arcsin(s) - ref - b0
                g = (-cy[:, :2] / speed[:, None] + (vy / speed**3)[:, None] * va[:, :2]) \
                    / np.sqrt(1 - s**2)[:, None]
                j_b = np.zeros((d.t.size, self.p))
                j_b[:, self.names.index("sideslip_offset")] = -1.0
                for j in range(nk):
                    j_b[:, col + 2 * j:col + 2 * j + 2] = b[:, j:j + 1] * g
            out.append((r_v, j_v, r_b, j_b, w))
            col += 2 * nk
        return out

    def prior(self, x: np.ndarray):
        """Prior pseudo-residuals (and Jacobian) in units of their std: the PRIORS and,
        with wind_drift, the random walk between knots."""
        rows, res = [], []
        for k, name in enumerate(self.names):
            key = name if k < self.n_shared else "wind"
            mean, std = PRIORS[key]
            e = np.zeros(self.p)
            e[k] = 1.0 / std
            rows.append(e)
            res.append((x[k] - mean) / std)
        if self.cfg.wind_drift is not None:
            col = self.n_shared
            for kn in self.knots:
                for j in range(kn.size - 1):
                    s = self.cfg.wind_drift * np.sqrt(kn[j + 1] - kn[j])
                    for a in range(2):
                        e = np.zeros(self.p)
                        e[col + 2 * (j + 1) + a], e[col + 2 * j + a] = 1.0 / s, -1.0 / s
                        rows.append(e)
                        res.append(e @ x)
                col += 2 * kn.size
        return np.array(res), np.array(rows)


def stack_residuals(ev, sig_v: float, sig_b: float):
    r = [e[0] / sig_v for e in ev] + [e[2] / sig_b for e in ev if e[2] is not None]
    j = [e[1] / sig_v for e in ev] + [e[3] / sig_b for e in ev if e[3] is not None]
    return np.concatenate(r), np.concatenate(j)
