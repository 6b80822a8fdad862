"""The findings of the data-compatibility checks (:mod:`flowangles.calibration.data_compatibility`).

:class:`CompatibilityFinding` (one channel or group: a unit, a jump, a stuck channel, an
inconsistency) and :class:`CompatibilityResult` (the findings of one record, with what each
check did).
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["KINDS", "CompatibilityFinding", "CompatibilityResult"]

KINDS = ("unit", "jump", "stuck", "inconsistent")
"""Kinds of finding: ``unit`` and ``jump`` refuse the data, ``stuck`` leaves a channel out,
``inconsistent`` (a check fails by no unit factor) is for the engineer to look at."""


@dataclass(frozen=True)
class CompatibilityFinding:
    """One finding of :func:`check_compatibility`.

    Attributes
    ----------
    kind : str
        ``unit``, ``jump``, ``stuck`` or ``inconsistent`` (:data:`KINDS`).
    channels : tuple of str
        The channels concerned.
    message : str
        One sentence naming the source, the channels, what is wrong, the likely unit or the
        sample and time, and the fix.
    factor : float or None
        For ``unit``: the channel as read over what it should be (57.3 for deg/s read as
        rad/s); for ``inconsistent``: the gain found.
    sample : int or None
        For ``jump``: the index (from 0) of the first sample after the step.
    time : float or None
        For ``jump``: the time of that sample [s].
    """

    kind: str
    channels: tuple[str, ...]
    message: str
    factor: float | None = None
    sample: int | None = None
    time: float | None = None

    def to_dict(self) -> dict:
        """The finding as a JSON-ready dict."""
        return {"kind": self.kind, "channels": list(self.channels), "message": self.message,
                "factor": self.factor, "sample": self.sample, "time": self.time}


@dataclass(frozen=True)
class CompatibilityResult:
    """The findings of :func:`check_compatibility` on one record.

    Attributes
    ----------
    source : str
        What was checked (a file name), the head of every message.
    findings : tuple of CompatibilityFinding
    checks : dict of str to str
        Each check and what it did (``"ran: ..."`` or ``"skipped: ..."``), with its numbers
        (gains, ratios) for the record.
    """

    source: str
    findings: tuple[CompatibilityFinding, ...] = ()
    checks: dict = field(default_factory=dict)

    @property
    def errors(self) -> tuple[CompatibilityFinding, ...]:
        """Findings that must refuse the data (``unit``, ``jump``)."""
        return tuple(f for f in self.findings if f.kind in ("unit", "jump"))

    @property
    def stuck(self) -> tuple[str, ...]:
        """Channels found stuck, to be left out."""
        return tuple(c for f in self.findings if f.kind == "stuck" for c in f.channels)

    @property
    def ok(self) -> bool:
        """No finding at all."""
        return not self.findings

    @property
    def message(self) -> str:
        """The messages of the errors, one per line ("" when there is none)."""
        return "\n".join(f.message for f in self.errors)
