"""Calibration models extended by candidate effects: :class:`EffectModel` wraps
:class:`~flowangles.model.fpr_model.FprModel` for
:func:`~flowangles.estimation.output_error.estimate_output_error`.

A :class:`ModelSpec` says which parameters the model carries:

* ``shared`` -- parameters of the flight-path reconstruction model itself (contract names:
  ``K_alpha``, ``bias_pda``, ``tau_alpha``, ``tau_<channel>``, ``bias_ax``, ``bias_p`` ...);
* ``wind`` -- a constant wind per maneuver with GPS velocities (else still air);
* ``extra`` -- terms on top of the model's outputs (computed in
  :mod:`flowangles.diagnosis.effect_terms`; ``P`` is the pressure part ``y - bias`` of a flow-angle
  channel, Eq. 4, ``G`` its gain ``K pdyn / (pi/180)`` [Pa/rad], or ``f`` for vanes):

  =====================  ======================================================  ======
  name                   change of the output                                    unit
  =====================  ======================================================  ======
  ``upwash_<c>``         ``+ u P``                                               -
  ``mach_slope_<c>``     ``+ k (M - M_ref) P / K``, i.e. ``K(M) = K + k (M - M_ref)`` 1/deg
  ``dp_noseboom``        ``+ dp P / pdyn`` on pda and pdb (pdyn = qc - dp)       Pa
  ``misalignment_<c>``   ``+ G m``                                               rad
  ``misalignment_roll``  pda ``+ phi G_a beta``, pdb ``- phi G_b alpha``         rad
  ``lever_arm_<x|y|z>``  ``+ G d(angle)`` of the probe velocity ``- omega x e``  m
  ``bias_<c>``           ``+ b`` (phi, theta, vtas)                              unit
  ``bias_<c>@<m>``       ``+ b`` on the rows of maneuver m                       unit
  ``scale_vtas``         ``+ s vtas``                                            -
  ``lag_<c>``            first-order lag of the whole channel, last (vanes:      s
                         the model's own ``lag_alpha``, ``lag_beta``)
  ``c_alpha_beta``       vanes: ``+ c beta`` (the model's own cross-coupling)    -
  ``scale_<ax..r>``      input ``(u - b) / (1 + s)``: the FprModel's own factor     -
  =====================  ======================================================  ======

  ``M_ref`` is the mean Mach number of the data. The input scale factors are parameters of
  the FprModel (its shared block; their sensitivities the model's: analytic for the
  accelerometers, one extra integration per gyro); every other sensitivity is analytic.

Parameter vector: ``[FprModel shared, extra, FprModel locals (initial conditions, wind)]``,
the Jacobian a :class:`~flowangles.model.jacobian.BlockJacobian` whose shared block holds
the extra terms' columns. :func:`prepare_data` builds the one sample set every compared model is
fitted to (so their costs compare): the ends of each maneuver and held GPS fixes are left out.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from flowangles.diagnosis.effect_terms import (
    EXTRA_CHANNELS,
    EXTRA_PREFIXES,
    Jac,
    apply_terms,
    lag_filter,
)
from flowangles.diagnosis.effects import Candidate
from flowangles.model.fpr_layout import INPUTS, is_model_parameter
from flowangles.model.fpr_model import FprModel
from flowangles.model.jacobian import BlockJacobian
from flowangles.model.kinematic_equations import DEFAULT_CONVENTIONS, Conventions
from flowangles.model.maneuver_channels import (
    NO_CORRECTIONS,
    AirDataCorrections,
    check_maneuver,
    default_estimate,
    mach_of,
    select_outputs,
    vector3,
)

__all__ = ["INPUT_SCALES", "EffectData", "EffectModel", "Installation", "ModelSpec", "lag_filter",
           "parameter_bounds", "prepare_data", "start_spec"]

INPUT_SCALES = tuple(f"scale_{c}" for c in INPUTS)
_BOUNDS = (("K_", (1e-3, 1.0)), ("f_", (0.2, 5.0)), ("tau_", (-0.4, 0.4)), ("lag_", (0.0, 1.0)),
           ("lever_arm_", (-2.0, 2.0)), ("mach_slope_", (-0.5, 0.5)), ("scale_", (-0.3, 0.3)),
           ("misalignment_", (-0.1, 0.1)), ("upwash_", (-0.5, 0.5)),
           ("dp_noseboom", (-2000.0, 2000.0)), ("c_alpha_beta", (-1.0, 1.0)),
           ("c_beta_alpha", (-1.0, 1.0)))


def parameter_bounds(name: str) -> tuple[float, float]:
    """(lower, upper) of a model parameter (``(-inf, inf)`` where none)."""
    base = name.split("[")[0]
    if base in ("bias_p", "bias_q", "bias_r"):
        return (-0.05, 0.05)
    for prefix, b in _BOUNDS:
        if base.startswith(prefix) and "@" not in base:
            return b
    return (-np.inf, np.inf)


@dataclass(frozen=True, eq=False)
class EffectData:
    """Maneuvers prepared for the diagnosis (one sample set for every model compared).

    Attributes
    ----------
    maneuvers : tuple of (str, dict)
        Name and channels [SI] of each maneuver (``pdyn`` corrected if a position error was
        given).
    outputs : tuple of str
    vane : bool
        Flow angles from vanes (``alpha``, ``beta``) instead of ``pda``, ``pdb``.
    probe_position_m, imu_position_m : ndarray (3,)
    gps_antenna_m : ndarray (3,) or None
    k_start : dict
        Manufacturer's ``K_alpha``, ``K_beta`` [1/deg].
    z : ndarray (N, m)
        Recorded outputs, NaN where not recorded or not compared: the first and last
        ``margin_s`` of every maneuver (so a delay never reaches outside the record), and
        GPS rows that repeat a held fix.
    t : ndarray (N,)
    segments : tuple of (int, int)
    mach : ndarray (N,)
        Mach number (NaN where unknown).
    conventions : Conventions
        Gravity and the sideslip definition of the reconstruction.
    vane_position_m : ndarray (3,) or None
        The vanes beside the probe, where they sit elsewhere (None: at the probe's).
    """

    maneuvers: tuple
    outputs: tuple
    vane: bool
    probe_position_m: np.ndarray
    imu_position_m: np.ndarray
    gps_antenna_m: np.ndarray | None
    k_start: dict
    z: np.ndarray
    t: np.ndarray
    segments: tuple
    mach: np.ndarray
    conventions: Conventions = DEFAULT_CONVENTIONS
    vane_position_m: np.ndarray | None = None

    @property
    def names(self) -> tuple[str, ...]:
        """Maneuver names."""
        return tuple(n for n, _ in self.maneuvers)

    @property
    def gps(self) -> bool:
        """GPS velocities are outputs."""
        return any(c.startswith("gps_") for c in self.outputs)


@dataclass(frozen=True)
class Installation:
    """Declared sensor positions relative to the c.g., body axes [m]: the probe, the
    accelerometers, the GPS antenna (None: GPS velocities are not fitted) and the vanes
    recorded beside the probe where they sit elsewhere (None: at the probe's)."""

    probe_position_m: tuple
    imu_position_m: tuple = (0.0, 0.0, 0.0)
    gps_antenna_m: tuple | None = None
    vane_position_m: tuple | None = None


def prepare_data(maneuvers, installation, k_per_deg: tuple = (0.079, 0.079),
                 margin_s: float = 0.5, outputs: Sequence[str] | None = None,
                 conventions: Conventions = DEFAULT_CONVENTIONS,
                 corrections: AirDataCorrections = NO_CORRECTIONS) -> EffectData:
    """Check the maneuvers and build the common sample set of the diagnosis.

    Parameters
    ----------
    maneuvers : mapping of str to mapping
        Per maneuver its channels (contract names, SI): ``t``, ``ax..r``, ``pdyn`` with
        ``pda``/``pdb`` (or ``alpha``/``beta``), ``vtas`` or GPS velocities.
    installation : Installation or array_like (3,)
        Declared positions [m] (an array: the probe's, the others at their defaults).
    k_per_deg : (float, float)
        Start values of ``K_alpha``, ``K_beta`` [1/deg].
    margin_s : float
        Samples within this time [s] of a maneuver's ends are not compared.
    outputs : sequence of str, optional
        Output channels (default: every recorded one the model knows).
    conventions : Conventions
        Gravity and the sideslip definition of the reconstruction.
    corrections : AirDataCorrections
        The known position errors (noseboom: ``pdyn`` before Eq. 4; basic system), the static
        ports' position and pressure against geometric height: ``pdyn``, ``h`` and ``vtas``
        are made the c.g.'s as ``calibrate`` makes them (``calibrator.corrected_channels``);
        default as recorded.
    """
    if not isinstance(installation, Installation):
        installation = Installation(installation)
    k_alpha_per_deg, k_beta_per_deg = k_per_deg
    imu_position_m, gps_antenna_m = installation.imu_position_m, installation.gps_antenna_m
    vane_position_m = installation.vane_position_m
    if not isinstance(maneuvers, Mapping) or not maneuvers:
        raise ValueError(f"maneuvers must be a non-empty mapping of name to channels, got "
                         f"{type(maneuvers).__name__} of {len(maneuvers) if maneuvers else 0}")
    if not 0.0 <= float(margin_s) <= 5.0:
        raise ValueError(f"margin_s must be within 0-5 s, got {margin_s!r}")
    probe = vector3("probe_position_m", installation.probe_position_m)
    imu = vector3("imu_position_m", imu_position_m)
    gps = None if gps_antenna_m is None else vector3("gps_antenna_m", gps_antenna_m)
    recorded = set().union(*(set(m) for m in maneuvers.values()))
    vane, outs = select_outputs(recorded, outputs, gps is not None)
    needed = list(INPUTS) + (["pdyn"] if {"pda", "pdb"} & set(outs) else [])
    checked = []
    for name, ch in maneuvers.items():
        m = check_maneuver(name, ch, needed, 5.0)
        checked.append((name, corrections.apply(name, m)))
    n = sum(len(m["t"]) for _, m in checked)
    z = np.full((n, len(outs)), np.nan)
    segs, a = [], 0
    for _, m in checked:
        t = m["t"]
        b = a + t.size
        keep = (t >= t[0] + margin_s) & (t <= t[-1] - margin_s)
        fresh = np.ones(t.size, bool)
        if "gps_time" in m:
            fresh = np.isclose(m["gps_time"], t, atol=1e-6, rtol=0.0)
        for j, c in enumerate(outs):
            if c in m:
                ok = keep & (fresh if c.startswith("gps_") else True)
                z[a:b, j] = np.where(ok, m[c], np.nan)
        segs.append((a, b))
        a = b
    mach = np.concatenate([mach_of(nm, m, required=False) for nm, m in checked])
    return EffectData(tuple(checked), outs, vane, probe, imu, gps,
                      {"K_alpha": float(k_alpha_per_deg), "K_beta": float(k_beta_per_deg)},
                      z, np.concatenate([m["t"] for _, m in checked]), tuple(segs), mach,
                      conventions, None if vane_position_m is None else
                      vector3("vane_position_m", vane_position_m))


@dataclass(frozen=True)
class ModelSpec:
    """The parameters a model carries (see the module docstring)."""

    shared: tuple[str, ...]
    extra: tuple[str, ...] = ()
    wind: bool = False

    def plus(self, candidate: Candidate) -> ModelSpec:
        """This spec with the parameters of `candidate` added."""
        shared, extra, wind = list(self.shared), list(self.extra), self.wind
        for p in candidate.parameters:
            if p == "wind":
                wind = True
            elif is_model_parameter(p):
                if p not in shared:
                    shared.append(p)
            elif p not in extra:
                extra.append(p)
        return replace(self, shared=tuple(shared), extra=tuple(extra), wind=wind)

    def minus(self, candidate: Candidate) -> ModelSpec:
        """This spec without the parameters of `candidate`."""
        drop = set(candidate.parameters)
        return replace(self, shared=tuple(p for p in self.shared if p not in drop),
                       extra=tuple(p for p in self.extra if p not in drop),
                       wind=self.wind and "wind" not in drop)

    def has(self, name: str) -> bool:
        """Whether parameter `name` (or ``"wind"``) is in the spec."""
        return name in self.shared or name in self.extra or (name == "wind" and self.wind)


def start_spec(data: EffectData, estimate: Sequence[str] | None = None) -> ModelSpec:
    """The contract's starting model of ``diagnose`` (or the parameters `estimate`)."""
    if estimate is None:
        estimate = default_estimate(
            (("f_alpha", "f_beta", "bias_alpha", "bias_beta") if data.vane else
             ("K_alpha", "K_beta", "bias_pda", "bias_pdb")) + ("bias_ax", "bias_ay", "bias_az"),
            data.outputs)
    shared, extra = [], []
    for p in estimate:
        (shared if is_model_parameter(p) else extra).append(p)
    for c, names in (("pda", ("K_alpha", "bias_pda")), ("pdb", ("K_beta", "bias_pdb")),
                     ("alpha", ("f_alpha", "bias_alpha")), ("beta", ("f_beta", "bias_beta"))):
        if c in data.outputs:
            shared += [n for n in names if n not in shared]
    return ModelSpec(tuple(shared), tuple(extra))


class EffectModel:
    """Calibration model of `spec` on `data`, callable as ``model(theta) -> (y, jac)``.

    Parameters
    ----------
    data : EffectData
    spec : ModelSpec
    start : mapping of str to float, optional
        Start values by parameter name (shared, extra, or local such as ``u0[dyn_01]``);
        others: the model's initial guess, 0 for the extra terms and the wind.

    Attributes
    ----------
    names : tuple of str
        ``[FprModel shared, extra, FprModel locals]``.
    theta0, lower, upper : ndarray
    free : ndarray of bool
    """

    def __init__(self, data: EffectData, spec: ModelSpec, start: Mapping | None = None):
        self.data, self.spec = data, spec
        start = dict(start or {})
        for p in spec.extra:
            if not (p in INPUT_SCALES or p.split("@")[0] in EXTRA_CHANNELS
                    or p.startswith(EXTRA_PREFIXES)):
                raise ValueError(f"spec: unknown parameter {p!r}")
        # the input scale factors are the FprModel's own (analytic for the accelerometers,
        # one integration each for the gyros): no rebuilt models, no central differences
        self.extra = tuple(p for p in spec.extra if p not in INPUT_SCALES and "@" not in p)
        shared = tuple(spec.shared) + tuple(p for p in spec.extra if p in INPUT_SCALES
                                            and p not in spec.shared)
        d = data
        base = FprModel(d.maneuvers, d.outputs, shared,
                        {**d.k_start, **{k: v for k, v in start.items() if k in shared}},
                        d.probe_position_m, d.imu_position_m, d.gps_antenna_m,
                        still_air=not spec.wind, conventions=d.conventions,
                        vane_position_m=d.vane_position_m)
        self.base = base
        self.outputs = base.outputs
        self.segments = base.segments
        # a zero shift of one maneuver (bias_<c>@<m>) is a local parameter of it, after the
        # FprModel's own: its column is that maneuver's rows alone
        self.at: list[list[str]] = [[] for _ in self.segments]
        for p in spec.extra:
            if "@" in p:
                man = p.split("@", 1)[1]
                if man not in d.names:
                    raise ValueError(f"spec: {p!r} names no maneuver of the data")
                self.at[d.names.index(man)].append(p)
        nb = len(base.shared)
        self._nb, self._ne = nb, len(self.extra)
        names = list(base.shared) + list(self.extra)
        theta0 = list(base.theta0[:nb]) + [start.get(p, 0.0) for p in self.extra]
        free = list(base.free_default[:nb]) + [True] * len(self.extra)
        fpr_idx, at_idx = list(range(nb)), []
        for seg in range(len(self.segments)):
            o0, o1 = int(base.offsets[seg]), int(base.offsets[seg + 1])
            for i in range(o0, o1):
                n = base.names[i]
                fpr_idx.append(len(names))
                names.append(n)
                theta0.append(start[n] if n in start else 0.0 if n.startswith("wind_")
                              else base.theta0[i])
                free.append(bool(base.free_default[i]))
            for p in self.at[seg]:
                at_idx.append(len(names))
                names.append(p)
                theta0.append(start.get(p, 0.0))
                free.append(True)
        self.names = tuple(names)
        self._fpr_idx, self._extra_idx = np.array(fpr_idx), np.arange(nb, nb + self._ne)
        self._at_idx = np.array(at_idx, dtype=int)
        self._at_names = tuple(p for ps in self.at for p in ps)
        self.theta0 = np.asarray(theta0, dtype=float)
        self.free = np.asarray(free, dtype=bool)
        self.keep_last, self._last = False, None   # see jacobian_at
        bounds = np.array([parameter_bounds(n) for n in self.names])
        self.lower, self.upper = bounds[:, 0], bounds[:, 1]
        self.theta0 = np.clip(self.theta0, self.lower, self.upper)
        self._dt = np.concatenate([np.full(b - a, float(np.median(np.diff(data.t[a:b]))))
                                   for a, b in data.segments])

    @property
    def fpr_spec(self) -> ModelSpec:
        """The spec of the FprModel alone (its shared parameters with the input scale
        factors, no extra terms)."""
        return ModelSpec(tuple(self.base.shared), (), self.spec.wind)

    def release(self) -> None:
        """Drop what the FprModel keeps between evaluations (the input integrals of the last
        parameters, its delay operators: several times the data in size) and the last
        evaluation kept by `keep_last`: a fit that is kept for its result needs none of it,
        and a later evaluation forms them again."""
        for m in (self.base, *self.base._parts):
            m.__dict__.pop("_ops", None)
            m._cache_key, m._cache = None, None
        self.keep_last, self._last = False, None

    def jacobian_at(self, theta: np.ndarray):
        """The :class:`BlockJacobian` at `theta`: the last evaluation's when it was there and
        `keep_last` kept it (a fit ends at its last evaluation), else evaluated."""
        last = self._last
        if last is not None and np.array_equal(last[0], theta):
            return last[1]
        return self(theta)[1]

    def split(self, theta: np.ndarray) -> tuple[np.ndarray, dict]:
        """The FprModel parameter vector and the extra terms (zero shifts too) by name."""
        theta = np.asarray(theta, dtype=float)
        ex = dict(zip(self.extra, theta[self._extra_idx], strict=True))
        ex.update(zip(self._at_names, theta[self._at_idx], strict=True))
        return theta[self._fpr_idx], ex

    def __call__(self, theta: np.ndarray, perturbed=None):
        """Outputs (N, m) and their :class:`BlockJacobian` at `theta` (`perturbed` as for
        :meth:`~flowangles.model.fpr_model.FprModel.evaluate`, at ``split(theta)[0]``)."""
        tb, ex = self.split(theta)
        base = self.base
        nb, ne = self._nb, self._ne
        y, jb = base.evaluate(tb, True, ne, perturbed)  # the extra columns zero, in place
        local, full = list(jb.local), jb.full
        for seg, ps in enumerate(self.at):  # room for the zero shifts' columns
            if ps:
                blk = local[seg]
                local[seg] = np.concatenate([blk, np.zeros(blk.shape[:2] + (len(ps),))], axis=2)
                full = None   # the blocks are no longer views of one array
        jac = Jac(jb.shared, local, self.segments)
        values = dict(zip(base.shared, tb[:nb], strict=True))
        values.update(ex)
        apply_terms(self, base, tb, values, y, jac)
        out = BlockJacobian(jac.shared, tuple(jac.local), self.segments, full)
        if self.keep_last:
            self._last = (np.array(theta, dtype=float), out)
        return y, out

    # ------------------------------------------------------------------ helpers for terms
    def column(self, name: str) -> int:
        """Shared column of parameter `name` (ValueError if it is not a shared one)."""
        i = self.names.index(name)
        if i >= self._nb + self._ne:
            raise ValueError(f"name must be a shared or extra parameter, got {name!r}")
        return i


