"""Calibration model for many maneuvers: flight-path reconstruction plus probe equations.

Parameter layout: ``[shared calibration parameters, local parameters of maneuver 0, of 1, ...]``
(names in :mod:`flowangles.model.fpr_layout`). Local parameters of a maneuver are its initial
conditions ``u0, v0, w0`` [m/s], ``phi0, theta0, psi0`` [rad], ``h0`` [m], its constant wind
``wind_n, wind_e, wind_d`` [m/s] where GPS velocities are outputs and the air is not declared
still, and its own output biases when they are per maneuver (the zero shifts of Eq. 7). Their
sensitivities touch only the maneuver's samples: the model returns a
:class:`~flowangles.model.jacobian.BlockJacobian`.

Outputs (each where recorded): ``pda``, ``pdb`` by Eq. 4/5, ``K * pdyn(t - tau_q) *
alpha_nb_deg(t - tau_alpha) + bias``, with ``pdyn`` the recorded channel and ``K`` either one
constant or one per Mach band of the sample (``K_alpha_mach1`` ...); vane angles ``alpha``,
``beta`` as ``f * angle(t - tau) + c * cross(t - tau) + bias`` (``c_alpha_beta``: the
cross-coupling of a side-mounted vane with the reconstructed sideslip, ``c_beta_alpha`` of a
sideslip vane with alpha), then the vane's own first-order lag ``lag_alpha``, ``lag_beta``
[s] (:func:`flowangles.model.probe.vane_lag`); ``vtas`` = ``|V|`` at the c.g. (the air data
computer's); ``phi, theta, psi, h``; ``gps_vn, gps_ve, gps_vd`` = ``R (V + omega x r_gps) +
wind``. Any of them may carry a delay ``tau_<channel>``. Inputs: the measured ``ax..az`` and
``p..r`` minus their biases and divided by one plus their scale factors (shared parameters
``scale_ax`` ... ``scale_r`` [-] where named: ``u_measured = (1 + scale) u + bias``), the
accelerometers corrected from ``imu_position_m`` to the c.g. Sensitivities are analytic
except for the gyro biases and scale factors (forward differences, one extra integration
each); those to the accelerometer scale factors come from the integrals of each measured
accelerometer axis (formed with the others in one batched integration).

The model's settings are grouped in :mod:`flowangles.model.fpr_settings`
(:class:`~flowangles.model.fpr_settings.SensorInstallation`,
:class:`~flowangles.model.fpr_settings.FprOptions`); its parameter vector is laid out by
:mod:`flowangles.model.fpr_parameters`, its output equations are
:mod:`flowangles.model.fpr_outputs`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from flowangles.model.delays import DelayOperator
from flowangles.model.fpr_layout import (
    INPUT_SCALES,
    INPUTS,
    delay_name,
)
from flowangles.model.fpr_outputs import FD_STEP, evaluate_outputs, local_terms, vane_lags
from flowangles.model.fpr_parameters import mach_band_columns, parameter_layout
from flowangles.model.fpr_settings import FprOptions, model_settings
from flowangles.model.jacobian import BlockJacobian
from flowangles.model.kinematic_equations import Conventions
from flowangles.model.kinematics import (
    cg_specific_force,
    flight_path,
    flow_angles,
    kinematic_integrals,
    smoothed_derivative,
)
from flowangles.model.rotations import cross
from flowangles.model.savitzky_golay import savgol_filter

__all__ = ["CHUNK_SAMPLES", "FD_STEP", "FprModel"]

CHUNK_SAMPLES = 32768
"""Samples of the runs of maneuvers evaluated together: the intermediate arrays of the
reconstruction (several kB a sample) stay those of a run, the Python overhead is shared."""

_DELAYED = {"pda": ("tau_alpha", "tau_q"), "pdb": ("tau_beta", "tau_q")}


def _once(fn):
    """`fn` called on the first call only, its result returned on every call."""
    kept = []

    def call():
        if not kept:
            kept.append(fn())
        return kept[0]
    return call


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
        Shared parameter names (estimated or held), e.g. ``K_alpha``, ``K_beta_mach2``,
        ``tau_psi``, ``scale_az``.
    shared_start : mapping of str to float
        Start values of the shared parameters (default 0, 1 for ``f_*``, 0.079 for K).
    installation : SensorInstallation or array_like (3,)
        The sensors' positions relative to the c.g. (or the probe tip's alone [m], body
        axes, with the others by name: ``imu_position_m``, ``gps_antenna_m``,
        ``vane_position_m``).
    *positional
        The former flat signature's arguments after the probe position, in its order
        (``imu_position_m, gps_antenna_m, still_air, delay_method, delay_margin_s,
        pdyn_smoothing_s, mach_bands, local_biases, conventions, vane_position_m``).
    options : FprOptions, optional
        The delays, the dynamic pressure of Eq. 5, the local terms and the conventions
        (:mod:`flowangles.model.fpr_settings`).
    **by_name
        A group by its name (``delays=``, ``dynamic_pressure=``, ``local=``) or the former
        keywords, each routed to its group: ``still_air``, ``local_biases`` (LocalTerms),
        ``delay_method``, ``delay_margin_s`` (DelaySettings), ``pdyn_smoothing_s``,
        ``mach_bands`` (DynamicPressureInput), ``conventions``, the sensor positions.
    """

    def __init__(self, maneuvers, outputs: Sequence[str], shared: Sequence[str],
                 shared_start: Mapping[str, float], installation=None, *positional,
                 options: FprOptions | None = None, **by_name):
        inst, opts = model_settings(installation, positional, options, by_name)
        conventions = opts.conventions
        if not isinstance(conventions, Conventions):
            raise ValueError(f"conventions must be a Conventions, got "
                             f"{type(conventions).__name__}")
        self.installation, self.options = inst, opts
        self.conventions = conventions
        self.outputs = tuple(outputs)
        self.delay_names = {c: delay_name(c, self.outputs) for c in self.outputs}
        self.shared = tuple(shared)
        self._col = {n: i for i, n in enumerate(self.shared)}
        self._accel_scaled = any(n in self._col for n in INPUT_SCALES[:3])
        self.maneuver_names = tuple(name for name, _ in maneuvers)
        self._installation(inst.probe_position_m, inst.imu_position_m, inst.gps_antenna_m,
                           inst.vane_position_m)
        self.delay_method = opts.delays.method
        self._inputs(maneuvers)
        self._recorded_outputs(maneuvers, opts.delays.margin_s)
        self._pdyn_smoothing_s = float(opts.dynamic_pressure.smoothing_s)
        self._dynamic_pressure(maneuvers, opts.dynamic_pressure.smoothing_s)
        self._bands(opts.dynamic_pressure.mach_bands, self.t.size)
        gps = any(c.startswith("gps_") for c in self.outputs)
        self._layout(maneuvers, shared_start, gps and not opts.local.still_air,
                     tuple(opts.local.local_biases))
        self._cache_key = None
        self._span_of_part = False   # a run of maneuvers of a larger model (see _part)
        self._parts = self._chunks()

    # ------------------------------------------------------------------ data
    def _installation(self, probe_position_m, imu_position_m, gps_antenna_m,
                      vane_position_m) -> None:
        """Sensor positions relative to the c.g., body axes [m]: the probe ``r_nb``, the vanes
        ``r_vane`` (the probe's unless they sit elsewhere beside it), the accelerometers
        ``r_imu``, the GPS antenna ``r_gps``."""
        self.r_nb = np.asarray(probe_position_m, dtype=float)
        # vanes beside the probe at a place of their own: their angles from the velocity there
        self.r_vane = self.r_nb if vane_position_m is None else np.asarray(vane_position_m,
                                                                            dtype=float)
        own = bool({"pda", "pdb"} & set(self.outputs)) and not np.array_equal(self.r_vane,
                                                                               self.r_nb)
        self._src = {c: (f"vane_{c}" if own else c) for c in ("alpha", "beta")}
        self.r_imu = np.asarray(imu_position_m, dtype=float)
        gps = [c for c in self.outputs if c.startswith("gps_")]
        if gps and gps_antenna_m is None:
            raise ValueError(f"gps_antenna_m is needed with GPS velocity outputs {gps}")
        self.r_gps = np.zeros(3) if gps_antenna_m is None else np.asarray(gps_antenna_m, float)

    def _inputs(self, maneuvers) -> None:
        """The maneuvers one after the other: their segments of rows, times ``t`` [s],
        measured specific force ``a_imu`` (N, 3) [m/s^2] and rates ``omega_m`` (N, 3) [rad/s],
        and the rates' smoothed derivative ``omega_dot`` (for the accelerometers' lever arm)."""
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

    def _recorded_outputs(self, maneuvers, delay_margin_s: float) -> None:
        """``z`` (N, m): the recorded outputs, NaN where a maneuver lacks the channel and, for
        a channel with a delay parameter, in the first and last `delay_margin_s` [s] of each
        maneuver (where ``t - tau`` would leave the record)."""
        self.z = np.full((self.t.size, len(self.outputs)), np.nan)
        for (a, b), (_, ch) in zip(self.segments, maneuvers, strict=True):
            for j, c in enumerate(self.outputs):
                if c in ch:
                    self.z[a:b, j] = np.asarray(ch[c], float)
        for j, c in enumerate(self.outputs):
            if set(_DELAYED.get(c, (self.delay_names[c],))) & set(self.shared):
                for a, b in self.segments:
                    edge = (self.t[a:b] < self.t[a] + delay_margin_s) | (
                        self.t[a:b] > self.t[b - 1] - delay_margin_s)
                    self.z[a:b, j][edge] = np.nan

    def _dynamic_pressure(self, maneuvers, smoothing_s: float) -> None:
        """``pdyn`` (N,) [Pa] of Eq. 5: the recorded channel smoothed over `smoothing_s` [s]
        (zeros when no output is a difference pressure)."""
        need_pdyn = any(c in self.outputs for c in ("pda", "pdb"))
        self.pdyn = np.concatenate([
            _smooth(np.asarray(ch["pdyn"], float), np.asarray(ch["t"], float), smoothing_s)
            if need_pdyn else np.zeros(len(ch["t"])) for _, ch in maneuvers])

    def _chunks(self) -> tuple:
        """Runs of consecutive maneuvers of about :data:`CHUNK_SAMPLES` samples, each a
        model of its own (none when all fit in one)."""
        runs, first, size = [], 0, 0
        for seg, (a, b) in enumerate(self.segments):
            if size and size + b - a > CHUNK_SAMPLES:
                runs.append((first, seg))
                first, size = seg, 0
            size += b - a
        runs.append((first, len(self.segments)))
        return tuple(self._part(s0, s1) for s0, s1 in runs) if len(runs) > 1 else ()

    def _part(self, s0: int, s1: int) -> FprModel:
        """The model of maneuvers `s0` to `s1 - 1` alone (views of their rows; parameters
        ``[shared, their locals]``): :meth:`evaluate` runs part by part, so that the
        intermediate arrays of the reconstruction and the delays stay the size of a part."""
        a, b = self.segments[s0][0], self.segments[s1 - 1][1]
        o0, o1 = int(self.offsets[s0]), int(self.offsets[s1])
        ns = len(self.shared)
        part = object.__new__(FprModel)
        part.__dict__.update(self.__dict__)
        for k in ("t", "a_imu", "omega_m", "omega_dot", "z", "pdyn", "band"):
            setattr(part, k, getattr(self, k)[a:b])
        part.maneuver_names = self.maneuver_names[s0:s1]
        part.starts = self.starts[s0:s1] - a
        part.segments = tuple((x - a, y - a) for x, y in self.segments[s0:s1])
        part.local_names = self.local_names[s0:s1]
        part.names = self.names[:ns] + self.names[o0:o1]
        part.offsets = self.offsets[s0 : s1 + 1] - o0 + ns
        part.theta0 = np.concatenate([self.theta0[:ns], self.theta0[o0:o1]])
        part.free_default = np.concatenate([self.free_default[:ns], self.free_default[o0:o1]])
        part.span, part._parts, part._span_of_part = (s0, s1, a, b), (), True
        return part

    def with_inputs(self, maneuvers) -> FprModel:
        """This model with the inputs ``ax..az``, ``p..r`` and ``pdyn`` of `maneuvers` (the
        same maneuvers and samples, e.g. with noise added to the inputs): the same model as
        one built from them, without building the layout, the recorded outputs and the start
        values again, and with this model's delay operators (they depend on the times only).
        """
        names = tuple(n for n, _ in maneuvers)
        if names != self.maneuver_names or any(
                len(ch["t"]) != b - a for (a, b), (_, ch) in zip(self.segments, maneuvers,
                                                                   strict=True)):
            raise ValueError(f"maneuvers must be this model's {len(self.segments)} maneuvers "
                             f"with their samples, got {len(names)}: {names[:3]}...")
        new = object.__new__(FprModel)
        new.__dict__.update({k: v for k, v in self.__dict__.items() if k != "_ops"})
        new._inputs(maneuvers)
        new._dynamic_pressure(maneuvers, self._pdyn_smoothing_s)
        new._cache_key, new._cache = None, None
        new._parts = new._chunks()
        for old, part in ((self, new), *zip(self._parts, new._parts, strict=True)):
            if "_ops" in old.__dict__:
                part._ops = dict(old._ops)
        return new

    # ------------------------------------------------------------------ layout
    _bands = mach_band_columns
    _layout = parameter_layout

    # ------------------------------------------------------------------ evaluation
    def _integrals(self, b_g, s_g, s_a, per_axis: bool = False):
        """Input integrals, body rates and (with `per_axis`) the integrals of each measured
        accelerometer axis ``e_i a_i`` (k, N, 3) each, for gyro biases `b_g` [rad/s] and
        scale factors `s_g`, `s_a` [-]; last a one-item list, the place of their
        :func:`~flowangles.model.kinematics.rotated_rate_integrals` once formed (all of it
        dropped with the cache)."""
        key = tuple(np.round(np.concatenate([b_g, s_g, s_a]), 15))
        if self._cache_key != key or (per_axis and self._cache[2] is None):
            omega = (self.omega_m - b_g) / (1.0 + s_g)
            a = cg_specific_force(self.a_imu / (1.0 + s_a), omega, self.omega_dot / (1.0 + s_g),
                                  self.r_imu)
            if per_axis:
                a = np.stack([a, *(self.a_imu * e for e in np.eye(3))])
            ints = kinematic_integrals(self.t, a, omega, self.starts)
            axes = None
            if per_axis:
                axes = (ints.int_a[1:], ints.int2_a[1:])
                ints = replace(ints, int_a=ints.int_a[0], int2_a=ints.int2_a[0])
            # the last slot: rotated_rate_integrals of these integrals, formed when needed
            self._cache = (ints, omega, axes, [None])
            self._cache_key = key
        return self._cache

    def _delay_operator(self, name: str, tau: float) -> DelayOperator:
        """The delay operator of `tau`, reused while tau stays (the finite-difference
        evaluations of the gyro terms and the step halvings keep the delays)."""
        cache = self.__dict__.setdefault("_ops", {})
        key = (name, float(tau))
        if key not in cache:
            if len(cache) > 16:
                cache.clear()
            cache[key] = DelayOperator(self.t, float(tau), self.starts, self.delay_method)
        return cache[key]

    def _value(self, theta, name, default=0.0):
        i = self._col.get(name)
        return default if i is None else theta[i]

    def __call__(self, theta: np.ndarray):
        """Outputs (N, m) and their :class:`BlockJacobian` at ``theta``."""
        return self.evaluate(theta, jacobian=True)

    def _input_errors(self, theta):
        """Accelerometer biases [m/s^2], gyro biases [rad/s], their scale factors [-]."""
        b_a, b_g, s_a, s_g = (np.array([self._value(theta, f"{k}_{c}") for c in chans])
                              for k, chans in (("bias", INPUTS[:3]), ("bias", INPUTS[3:]),
                                               ("scale", INPUTS[:3]), ("scale", INPUTS[3:])))
        return b_a, b_g, s_a, s_g

    def _states(self, theta, per_axis: bool = False):
        b_a, b_g, s_a, s_g = self._input_errors(theta)
        ints, omega = self._integrals(b_g, s_g, s_a, per_axis)[:2]
        loc = [theta[self.offsets[s] : self.offsets[s + 1]] for s in range(len(self.segments))]
        # a = (a_measured - bias) / (1 + scale): the bias enters as bias / (1 + scale)
        path = flight_path(ints, np.array([x[0:3] for x in loc]), np.array([x[3:6] for x in loc]),
                           np.array([x[6] for x in loc]), bias_a=b_a / (1.0 + s_a),
                           g=self.conventions.gravity_m_s2)
        return path, omega, loc

    def run_paths(self, theta: np.ndarray):
        """The reconstructed flight of each run of maneuvers at `theta`, one run at a time.

        Yields ``(first_segment, first_row, path, omega, local)`` per run (the whole model
        when it is not split into runs, see :data:`CHUNK_SAMPLES`): the run's
        :class:`~flowangles.model.kinematics.FlightPath` on its own rows, from the input
        integrals its evaluations cached, its body rates (N_run, 3) [rad/s] and the local
        parameters of its maneuvers.
        """
        theta = np.asarray(theta, dtype=float)
        if not self._parts:
            path, omega, loc = self._states(theta)
            yield 0, 0, path, omega, loc
            return
        ns = len(self.shared)
        for part in self._parts:
            s0, s1, a, _ = part.span
            th = np.concatenate([theta[:ns], theta[self.offsets[s0] : self.offsets[s1]]])
            path, omega, loc = part._states(th)
            yield s0, a, path, omega, loc

    def reconstructed(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        """Reconstructed flight at the probe without delays or sensor errors (N,) each.

        Keys ``alpha``, ``beta`` [rad] at the probe, ``vtas`` [m/s] at the c.g., ``phi``,
        ``theta``, ``psi`` [rad], ``h`` [m].
        """
        runs = []
        for _, _, path, omega, _ in self.run_paths(theta):  # each run from its cached integrals
            alpha, beta, _, _ = flow_angles(path.velocity + cross(omega, self.r_nb),
                                             self.conventions.sideslip)
            runs.append({"alpha": alpha, "beta": beta,
                         "vtas": np.linalg.norm(path.velocity, axis=1), "phi": path.euler[:, 0],
                         "theta": path.euler[:, 1], "psi": path.euler[:, 2], "h": path.height})
        return {k: np.concatenate([r[k] for r in runs]) for k in runs[0]}

    @property
    def differenced(self) -> tuple[str, ...]:
        """The shared parameters whose sensitivities are forward differences: the gyro biases
        and scale factors (see :meth:`perturbed_outputs`)."""
        return tuple(n for n in ("bias_p", "bias_q", "bias_r", *INPUT_SCALES[3:])
                     if n in self._col)

    def perturbed_outputs(self, theta: np.ndarray, name: str) -> np.ndarray:
        """Outputs (N, m) at `theta` with the parameter `name` of :attr:`differenced` stepped
        by :data:`FD_STEP`: what the forward difference of its column evaluates (elsewhere,
        e.g. in another process, beside :meth:`evaluate` given them as `perturbed`)."""
        tp = np.array(theta, dtype=float)
        tp[self._col[name]] += FD_STEP
        return self.evaluate(tp, False)[0]

    def evaluate(self, theta: np.ndarray, jacobian: bool = True, extra: int = 0,
                 perturbed=None):
        """Model outputs (N, m), and (if ``jacobian``) their BlockJacobian, at ``theta``.

        `extra` zero columns follow the shared ones in the Jacobian (its ``shared`` block has
        ``n_shared + extra`` columns): room for terms a wrapping model adds
        (:class:`~flowangles.diagnosis.effect_models.EffectModel`) without copying the Jacobian.
        Evaluated maneuver by maneuver, into one Jacobian array. `perturbed`, optional: a
        callable returning ``{name: perturbed_outputs(theta, name)}`` for every name of
        :attr:`differenced`, called once when they are needed (the same columns, the outputs
        formed elsewhere).
        """
        theta = np.asarray(theta, dtype=float)
        if perturbed is not None:
            perturbed = _once(perturbed)
        if not self._parts:
            return self._evaluate(theta, jacobian, extra, None, perturbed)
        ns, n, m = len(self.shared), self.t.size, len(self.outputs)
        q = ns + extra
        y = np.empty((n, m))
        full = np.zeros((n, m, q + max(len(x) for x in self.local_names))) if jacobian else None
        local = []
        for part in self._parts:
            s0, s1, a, b = part.span
            o0, o1 = self.offsets[s0], self.offsets[s1]
            th = np.concatenate([theta[:ns], theta[o0:o1]])
            width = q + max(len(x) for x in part.local_names)
            out = full[a:b, :, :width] if jacobian else None
            y[a:b], jp = part._evaluate(th, jacobian, extra, out, perturbed)
            if jacobian:
                local.extend(jp.local)
        if not jacobian:
            return y, None
        return y, BlockJacobian(full[:, :, :q], tuple(local), self.segments, full)

    _evaluate = evaluate_outputs
    _lags = vane_lags
    _local_terms = local_terms
