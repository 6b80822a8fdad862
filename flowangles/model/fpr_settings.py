"""The settings of the flight-path reconstruction model, grouped by their physics.

:class:`~flowangles.model.fpr_model.FprModel` takes, beside the maneuvers, the outputs and the
shared parameters, the installation of its sensors (:class:`SensorInstallation`) and its
options (:class:`FprOptions`: the delays of Eq. 9, the dynamic pressure of Eq. 5, the local
parameters of each maneuver, the conventions). :func:`model_settings` routes the keywords
(and the positional arguments) of the model's former flat signature to their groups, so that
``FprModel(..., probe, imu, gps, still_air=True)`` keeps working.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from flowangles.model.kinematic_equations import DEFAULT_CONVENTIONS, Conventions

__all__ = ["DelaySettings", "DynamicPressureInput", "FprOptions", "LocalTerms",
           "SensorInstallation", "model_settings"]


@dataclass(frozen=True)
class SensorInstallation:
    """Sensor positions relative to the c.g., body axes [m].

    Attributes
    ----------
    probe_position_m : array_like (3,)
        The five-hole probe's tip (or the vanes' place, for vanes alone).
    imu_position_m : array_like (3,)
        The accelerometers (their lever arm, corrected to the c.g.).
    gps_antenna_m : array_like (3,), optional
        The GPS antenna (required with GPS velocity outputs).
    vane_position_m : array_like (3,), optional
        Vanes fitted beside the probe, where they sit elsewhere: their angles (outputs
        ``alpha``, ``beta`` with ``pda``/``pdb``) from the velocity at that point.
    """

    probe_position_m: Sequence[float] | np.ndarray
    imu_position_m: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0)
    gps_antenna_m: Sequence[float] | np.ndarray | None = None
    vane_position_m: Sequence[float] | np.ndarray | None = None


@dataclass(frozen=True)
class DelaySettings:
    """The time delays of the outputs (Eq. 9).

    Attributes
    ----------
    method : {"cubic", "linear"}
        Interpolation of ``y(t - tau)``.
    margin_s : float
        A channel with a delay parameter is not fitted in the first and last `margin_s` [s]
        of each maneuver, where ``t - tau`` would fall outside the record (so ``|tau|`` must
        stay below it).
    """

    method: str = "cubic"
    margin_s: float = 0.5


@dataclass(frozen=True)
class DynamicPressureInput:
    """The recorded dynamic pressure as it enters Eq. 5, and the K it multiplies.

    Attributes
    ----------
    smoothing_s : float
        Length [s] of the Savitzky-Golay filter (cubic) applied to the recorded ``pdyn``
        (0: none). Dynamic pressure varies slowly; its noise would otherwise dominate the
        sensitivity to ``tau_q`` (errors in variables, biasing ``tau_q`` towards zero).
    mach_bands : sequence of ndarray of int, optional
        Per maneuver, the Mach band (0, 1, ...) of each sample; needed when a shared name is
        a band of K (``K_alpha_mach1`` is band 0).
    """

    smoothing_s: float = 1.0
    mach_bands: Sequence[np.ndarray] | None = None


@dataclass(frozen=True)
class LocalTerms:
    """What each maneuver estimates beside its initial conditions.

    Attributes
    ----------
    still_air : bool
        No wind parameters with GPS outputs (the wind held at zero).
    local_biases : sequence of str
        Output biases (``bias_pda``, ``bias_pdb``, ``bias_alpha``, ``bias_beta``) estimated
        per maneuver (the zero shifts of Eq. 7), as local parameters, instead of shared.
    """

    still_air: bool = False
    local_biases: Sequence[str] = ()


@dataclass(frozen=True)
class FprOptions:
    """The options of the model: :class:`DelaySettings`, :class:`DynamicPressureInput`,
    :class:`LocalTerms` and the :class:`~flowangles.model.kinematic_equations.Conventions`
    (gravity, the sideslip definition) of the reconstruction.

    Examples
    --------
    >>> opts = FprOptions(delays=DelaySettings(margin_s=0.7))
    >>> opts.delays, opts.local.still_air
    (DelaySettings(method='cubic', margin_s=0.7), False)
    """

    delays: DelaySettings = field(default_factory=DelaySettings)
    dynamic_pressure: DynamicPressureInput = field(default_factory=DynamicPressureInput)
    local: LocalTerms = field(default_factory=LocalTerms)
    conventions: Conventions = DEFAULT_CONVENTIONS


# the former flat signature: each name to (group, field); its positional order after the probe
_ROUTE = {
    "probe_position_m": ("installation", "probe_position_m"),
    "imu_position_m": ("installation", "imu_position_m"),
    "gps_antenna_m": ("installation", "gps_antenna_m"),
    "vane_position_m": ("installation", "vane_position_m"),
    "still_air": ("local", "still_air"),
    "local_biases": ("local", "local_biases"),
    "delay_method": ("delays", "method"),
    "delay_margin_s": ("delays", "margin_s"),
    "pdyn_smoothing_s": ("dynamic_pressure", "smoothing_s"),
    "mach_bands": ("dynamic_pressure", "mach_bands"),
    "conventions": ("options", "conventions"),
}
_POSITIONAL = ("imu_position_m", "gps_antenna_m", "still_air", "delay_method", "delay_margin_s",
               "pdyn_smoothing_s", "mach_bands", "local_biases", "conventions",
               "vane_position_m")
_GROUPS = {"delays": DelaySettings, "dynamic_pressure": DynamicPressureInput,
           "local": LocalTerms}


def model_settings(installation, positional: tuple, options: FprOptions | None,
                   by_name: Mapping) -> tuple[SensorInstallation, FprOptions]:
    """(SensorInstallation, FprOptions) from the model's arguments.

    Parameters
    ----------
    installation : SensorInstallation or array_like (3,) or None
        The installation, or (the former signature) the probe position [m].
    positional : tuple
        The former signature's positional arguments after the probe position
        (``imu_position_m, gps_antenna_m, still_air, delay_method, ...``).
    options : FprOptions or None
    by_name : mapping
        The former keywords (``still_air=``, ``delay_margin_s=``, ``vane_position_m=`` ...)
        or a group by its name (``delays=``, ``dynamic_pressure=``, ``local=``).

    Raises
    ------
    TypeError
        An unknown keyword, too many positional arguments, a field given twice, or a group
        and one of its fields both given.

    Examples
    --------
    The former ``FprModel(..., probe, imu, still_air=True)``:

    >>> inst, opts = model_settings((8.6, 0.0, 0.5), ((0.3, 0.0, 0.1),), None,
    ...                             {"still_air": True})
    >>> inst.imu_position_m, opts.local.still_air, opts.delays.margin_s
    ((0.3, 0.0, 0.1), True, 0.5)
    >>> model_settings((8.6, 0.0, 0.5), (), None, {"delay_margin": 0.7})
    Traceback (most recent call last):
    ...
    TypeError: FprModel() got an unexpected keyword argument 'delay_margin'
    """
    if len(positional) > len(_POSITIONAL):
        raise TypeError(f"FprModel() takes at most {5 + len(_POSITIONAL)} positional "
                        f"arguments, got {5 + len(positional)}")
    given = dict(zip(_POSITIONAL, positional, strict=False))
    for k, v in by_name.items():
        if k in given:
            raise TypeError(f"FprModel() got multiple values for argument {k!r}")
        given[k] = v
    groups = {g: given.pop(g) for g in _GROUPS if g in given}
    unknown = [k for k in given if k not in _ROUTE]
    if unknown:
        raise TypeError(f"FprModel() got an unexpected keyword argument {unknown[0]!r}")
    if isinstance(installation, SensorInstallation):
        if any(_ROUTE[k][0] == "installation" for k in given):
            raise TypeError("FprModel() got installation= as a SensorInstallation and sensor "
                            "positions by name: give one or the other")
        inst = installation
    else:
        if installation is not None and "probe_position_m" in given:
            raise TypeError("FprModel() got multiple values for argument 'probe_position_m'")
        pos = {f: given[k] for k, (g, f) in _ROUTE.items() if g == "installation" and k in given}
        if installation is not None:
            pos["probe_position_m"] = installation
        if "probe_position_m" not in pos:
            raise TypeError("FprModel() needs installation= (a SensorInstallation) or the "
                            "probe position probe_position_m=")
        inst = SensorInstallation(**pos)
    opts = FprOptions() if options is None else options
    if not isinstance(opts, FprOptions):
        raise TypeError(f"options must be an FprOptions, got {type(opts).__name__}")
    for g, cls in _GROUPS.items():
        mine = {f: given[k] for k, (gg, f) in _ROUTE.items() if gg == g and k in given}
        if g in groups and mine:
            named = [k for k, (gg, _) in _ROUTE.items() if gg == g and k in given]
            raise TypeError(f"FprModel() got {g}= and {', '.join(named)}=: give one or the "
                            "other")
        if g in groups and not isinstance(groups[g], cls):
            raise TypeError(f"{g} must be a {cls.__name__}, got {type(groups[g]).__name__}")
        if g in groups or mine:
            new = groups[g] if g in groups else replace(getattr(opts, g), **mine)
            opts = replace(opts, **{g: new})
    if "conventions" in given:
        opts = replace(opts, conventions=given["conventions"])
    return inst, opts
