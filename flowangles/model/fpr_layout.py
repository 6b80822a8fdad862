"""Names, units and start values of the flight-path reconstruction model's parameters.

Shared (calibration) parameters carry the contract's names (``K_alpha``, ``bias_pda``,
``tau_q``, ``tau_<channel>`` ...), plus the Mach-band extensions ``K_alpha_mach1``,
``K_alpha_mach2`` ... (one sensitivity per Mach band). Local parameters belong to one maneuver
and are named ``u0[dyn_01]``: its initial conditions (:data:`STATE_PARAMETERS`), its wind
(:data:`WIND_PARAMETERS`, with GPS outputs), and, with biases per maneuver, its own output
biases (``bias_pda[dyn_01]``). The scale factors of the inputs (:data:`INPUT_SCALES`,
``scale_ax`` ... ``scale_r`` [-], ``u_measured = (1 + scale) u + bias``) are shared too, an
optional term beyond the contract's names.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

import numpy as np

from flowangles.model.probe import DEG
from flowangles.model.rotations import euler_to_quat, quat_rotate

__all__ = ["CORE_PARAMETERS", "INPUTS", "INPUT_SCALES", "NEEDS", "OUTPUTS", "OUTPUT_BIASES",
           "STATE_PARAMETERS", "VANE_DELAYS", "VANE_INSTALLATION", "WIND_PARAMETERS",
           "band_name", "band_of", "default_start", "delay_name", "initial_guess",
           "is_model_parameter", "unit_of", "uses_vanes"]

INPUTS = ("ax", "ay", "az", "p", "q", "r")
OUTPUTS = ("pda", "pdb", "alpha", "beta", "vtas", "phi", "theta", "psi", "h",
           "gps_vn", "gps_ve", "gps_vd")
STATE_PARAMETERS = ("u0", "v0", "w0", "phi0", "theta0", "psi0", "h0")
WIND_PARAMETERS = ("wind_n", "wind_e", "wind_d")
VANE_INSTALLATION = ("c_alpha_beta", "c_beta_alpha", "lag_alpha", "lag_beta")
"""Installation effects of vanes [-, -, s, s]: the cross-coupling of a vane on the side of the
fuselage (``alpha_m = f_alpha alpha + c_alpha_beta beta + bias_alpha``, beta the
reconstruction's where no sideslip is measured) and the vane's own first-order lag."""
VANE_DELAYS = ("tau_vane_alpha", "tau_vane_beta")
"""Recording delays [s] of the vanes when the five-hole probe is fitted beside them: the
probe's ``pda``/``pdb`` keep the contract's ``tau_alpha``/``tau_beta`` (:func:`delay_name`)."""
CORE_PARAMETERS = ("K_alpha", "K_beta", "bias_pda", "bias_pdb", "f_alpha", "f_beta",
                   "bias_alpha", "bias_beta", "tau_alpha", "tau_beta", "tau_q", "bias_ax",
                   "bias_ay", "bias_az", "bias_p", "bias_q", "bias_r", *VANE_INSTALLATION,
                   *VANE_DELAYS)
INPUT_SCALES = tuple(f"scale_{c}" for c in INPUTS)
"""Scale factors of the accelerometers and gyros [-]: ``u_measured = (1 + scale) u + bias``."""
OUTPUT_BIASES = {"bias_pda": "pda", "bias_pdb": "pdb", "bias_alpha": "alpha",
                 "bias_beta": "beta"}
"""Output biases (zero shifts of Eq. 7) and their channel: those that may be per maneuver."""
NEEDS = {"K_alpha": "pda", "bias_pda": "pda", "K_beta": "pdb", "bias_pdb": "pdb",
         "f_alpha": "alpha", "bias_alpha": "alpha", "f_beta": "beta", "bias_beta": "beta",
         "tau_q": "pda|pdb", "tau_alpha": "pda|alpha", "tau_beta": "pdb|beta",
         "c_alpha_beta": "alpha", "c_beta_alpha": "beta", "lag_alpha": "alpha",
         "lag_beta": "beta", "tau_vane_alpha": "alpha", "tau_vane_beta": "beta"}
"""Output channel(s) a shared parameter acts on (``|``: any of them)."""

_DEFAULT_START = {"f_alpha": 1.0, "f_beta": 1.0, "K_alpha": 0.079, "K_beta": 0.079}
_UNITS = (("lag_", "s"), ("c_alpha_beta", "-"), ("c_beta_alpha", "-"), ("bias_alpha", "rad"),
          ("bias_beta", "rad"), ("bias_pd", "Pa"), ("bias_a", "m/s^2"),
          ("K_", "1/deg"), ("tau_", "s"), ("bias_", "rad/s"), ("f_", "-"), ("wind_", "m/s"),
          ("h0", "m"), ("phi0", "rad"), ("theta0", "rad"), ("psi0", "rad"), ("scale_", "-"))
_BAND = re.compile(r"^(K_alpha|K_beta)_mach(\d+)$")


def unit_of(name: str) -> str:
    """Unit of a parameter name (``"m/s"`` for the initial velocities ``u0, v0, w0``)."""
    base = name.split("[")[0]
    for prefix, unit in _UNITS:
        if base.startswith(prefix):
            return unit
    return "m/s"


def delay_name(channel: str, outputs) -> str:
    """The recording delay of output `channel`: ``tau_alpha``/``tau_beta`` for ``pda``/``pdb``
    (the paper's), ``tau_<channel>`` for any other, except a vane angle fitted beside the
    probe (``alpha`` with ``pda``, ``beta`` with ``pdb`` among `outputs`): ``tau_vane_alpha``,
    ``tau_vane_beta``, one delay per sensor."""
    probe = {"alpha": "pda", "beta": "pdb"}
    if channel in probe and probe[channel] in outputs:
        return f"tau_vane_{channel}"
    return {"pda": "tau_alpha", "pdb": "tau_beta"}.get(channel, f"tau_{channel}")


def uses_vanes(recorded) -> bool:
    """The vane variant (scale factors and biases of ``alpha``, ``beta``) when no difference
    pressure is recorded and at least one vane angle is: any subset of the flow-angle sensors
    (an angle-of-attack vane alone, a sideslip vane alone, both). With ``pda``/``pdb`` the
    probe model is used, and vane angles recorded beside them are fitted with it
    (:func:`flowangles.model.maneuver_channels.select_outputs`: one delay per sensor,
    :func:`delay_name`)."""
    recorded = set(recorded)
    return not ({"pda", "pdb"} & recorded) and bool({"alpha", "beta"} & recorded)


def band_name(base: str, band: int) -> str:
    """``K_alpha_mach1`` for band 0 of ``K_alpha`` (bands are counted from 1 in names)."""
    return f"{base}_mach{band + 1}"


def band_of(name: str) -> tuple[str, int] | None:
    """``("K_alpha", 0)`` for ``K_alpha_mach1``; None for any other name."""
    m = _BAND.match(name)
    return None if m is None else (m.group(1), int(m.group(2)) - 1)


def is_model_parameter(name: str) -> bool:
    """Whether the model knows `name`: a core parameter, a Mach band of K, ``tau_<output>``."""
    return (name in CORE_PARAMETERS or band_of(name) is not None
            or (name.startswith("tau_") and name[4:] in OUTPUTS))


def default_start(name: str) -> float:
    """Start value of a shared parameter without a given one (0; 1 for ``f_*``; 0.079 for K)."""
    band = band_of(name)
    return _DEFAULT_START.get(band[0] if band else name, 0.0)


def initial_guess(ch: Mapping[str, np.ndarray], k_alpha: float, k_beta: float,
                  biases: Mapping[str, float]) -> dict:
    """Start values of a maneuver's local parameters from its first samples.

    The airspeed from ``vtas`` (or the GPS velocity), the flow angles from ``pda``/``pdb``
    by Eq. 4 with the start sensitivities [1/deg] and biases [Pa] (or from vanes, or
    alpha = theta), attitude and height as recorded, the wind as the GPS velocity minus the
    air velocity.
    """
    def first(name, default):
        return float(np.mean(np.asarray(ch[name], float)[:5])) if name in ch else default

    speed = first("vtas", np.nan)
    if not np.isfinite(speed):
        speed = float(np.linalg.norm([first(f"gps_v{x}", np.nan) for x in "ned"]))
    pdyn = first("pdyn", np.nan)
    if "pda" in ch and pdyn > 0:
        alpha = (first("pda", 0.0) - biases.get("bias_pda", 0.0)) / (k_alpha * pdyn) * DEG
    else:
        alpha = first("alpha", first("theta", 0.05))
    if "pdb" in ch and pdyn > 0:
        beta = (first("pdb", 0.0) - biases.get("bias_pdb", 0.0)) / (k_beta * pdyn) * DEG
    else:
        beta = first("beta", 0.0)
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
