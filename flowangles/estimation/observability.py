"""What a campaign's channels leave undetermined in the flight-path reconstruction.

Without a heading (``psi``) and without GPS velocities nothing the model outputs depends on
the heading: the initial heading of every maneuver is not estimated, a heading delay cannot
be, and the yaw-rate gyro bias loses the channel that sees it best (its integral is the
heading drift). What remains of it comes through the Euler-angle kinematics (Eq. of the
reconstruction: ``theta_dot = q cos(phi) - r sin(phi)``, ``phi_dot = p + tan(theta) (q
sin(phi) + r cos(phi))``) in banked or pitched flight, and through the sideslip (``v_dot =
... - r u``) where a sideslip is measured or a vane's cross-coupling sees it. Without a
sideslip (no ``beta``, ``pdb``, GPS) the initial sideslip and the lateral accelerometer bias
are seen only through such a cross-coupling or, to second order, the airspeed.

:func:`observability` states this for a calibration's outputs and estimated parameters as
:class:`ObservabilityNote` items (``estimates.json``'s ``observability``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

__all__ = ["ObservabilityNote", "observability"]


@dataclass(frozen=True)
class ObservabilityNote:
    """One term and what the recorded channels let the estimation know of it.

    Attributes
    ----------
    term : str
        Parameter name (``psi0`` for the initial heading of every maneuver).
    status : str
        ``unobservable`` (not estimated: nothing depends on it), ``reduced`` (estimated, from
        less than a full set of channels: see `through` and the std), ``observable``.
    through : str
        The channels and the flight that determine it (or why nothing does).
    std : float or None
        The standard deviation it got (estimated terms) [its unit].
    """

    term: str
    status: str
    through: str
    std: float | None = None

    def to_dict(self) -> dict:
        return {"term": self.term, "status": self.status, "through": self.through,
                "std": self.std}

    @property
    def message(self) -> str:
        std = "" if self.std is None else f" (std {self.std:.2g})"
        return f"{self.term}: {self.status}{std}: {self.through}"


def observability(outputs: Sequence[str], estimated: Sequence[str],
                  std: Mapping[str, float] | None = None) -> tuple[ObservabilityNote, ...]:
    """Notes on the heading and sideslip terms a campaign without those channels leaves.

    Parameters
    ----------
    outputs : sequence of str
        The fitted output channels.
    estimated : sequence of str
        The shared parameters estimated.
    std : mapping of str to float, optional
        Their standard deviations.

    Returns
    -------
    tuple of ObservabilityNote
        Empty when heading (or GPS velocities) and sideslip (or GPS) are recorded.
    """
    outs, est, std = set(outputs), set(estimated), dict(std or {})
    gps = bool(outs & {"gps_vn", "gps_ve", "gps_vd"})
    sideslip = bool(outs & {"beta", "pdb"}) or gps
    coupled = "c_alpha_beta" in est
    notes: list[ObservabilityNote] = []
    if "psi" not in outs and not gps:
        notes.append(ObservabilityNote(
            "psi0", "unobservable", "no heading (psi) nor GPS velocities: the initial heading "
            "of every maneuver is held and no output depends on it (tau_psi cannot be "
            "estimated either)"))
        through = ["theta and phi in banked or pitched flight (Euler-angle kinematics)"]
        if sideslip:
            through.append("the measured sideslip (v_dot = ... - r u)")
        elif coupled:
            through.append("the reconstructed sideslip the vane's cross-coupling sees")
        if "bias_r" in est:
            notes.append(ObservabilityNote(
                "bias_r", "reduced", "without the heading, whose drift is its integral, only "
                "through " + " and ".join(through), std.get("bias_r")))
        else:
            notes.append(ObservabilityNote(
                "bias_r", "unobservable", "not estimated; without the heading only "
                + " and ".join(through) + " would see it (add bias_r to estimate it)"))
    if not sideslip:
        via = ("the vane's cross-coupling with the sideslip (c_alpha_beta) and, to second "
               "order, vtas" if coupled else "vtas, to second order (|V| hardly changes with a "
               "small sideslip): poorly determined")
        notes.append(ObservabilityNote(
            "v0", "reduced", "no sideslip (beta, pdb) nor GPS: the initial sideslip of every "
            "maneuver only through " + via))
        if "bias_ay" in est:
            notes.append(ObservabilityNote(
                "bias_ay", "reduced", "its integral is a sideslip drift: seen only through "
                + via, std.get("bias_ay")))
    if notes:
        named = {n.term for n in notes}
        rest = [p for p in estimated if p not in named]
        if rest:
            notes.append(ObservabilityNote(
                ", ".join(rest), "observable", "the remaining estimated terms, from the "
                "channels recorded (their std in parameters)"))
    return tuple(notes)
