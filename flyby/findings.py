"""One type for what an analysis found that its model left out: :class:`Finding`.

The diagnosis (``diagnosis.json``: a time delay, a lever arm), the wind box (``windbox.json``:
innovations not white, turbulence) and the static fit (``position_error.json``: residuals
that depend on the flap setting) each name an effect, the channel it acts on, its size with
a standard deviation and one sentence of explanation. They are written as JSON objects of
one layout::

    {"effect": "time_delay", "channel": "pdb", "value": 0.13, "std": 0.0006, "unit": "s",
     "explanation": "pdb lags the model by 0.13 s ...", "maneuver": "wbx_01", ...}

and read back into this one frozen type; keys beyond these (a diagnosis' likelihood tests,
the offsets of each flap setting) are kept in :attr:`Finding.details` and written back
unchanged. (In ``flyby`` because the static fit has findings too and ``flyby`` never imports
``flowangles``.)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from flyby.messages import brief
from flyby.result_fields import frozen

__all__ = ["Finding", "read_findings"]

_CORE = ("effect", "channel", "value", "std", "unit", "explanation", "maneuver")


def _number(x: Any, where: str, key: str) -> float | None:
    if x is None:
        return None
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ValueError(f"{where}: {key!r} must be a number or null, got {brief(x)}")
    return float(x)


def _text(x: Any, where: str, key: str) -> str | None:
    if x is None:
        return None
    if not isinstance(x, str):
        raise ValueError(f"{where}: {key!r} must be a string or null, got {brief(x)}")
    return x


@dataclass(frozen=True)
class Finding:
    """An effect an analysis found missing from its model, with its size.

    Attributes
    ----------
    effect : str
        The effect's name in the catalog (``time_delay``, ``turbulence``,
        ``flap_dependence`` ...).
    channel : str or None
        The recorded channel it acts on (None: the analysis as a whole).
    value, std : float or None
        Its size and standard deviation [unit]; None where the analysis gives none.
    unit : str
        Unit of `value`.
    explanation : str
        One sentence: what was seen and what it means.
    maneuver : str or None
        The maneuver it was seen in, where it is one.
    details : mapping
        Every other key of the file's object (tests, parameters, residuals before and
        after), read-only.
    """

    effect: str
    channel: str | None = None
    value: float | None = None
    std: float | None = None
    unit: str = ""
    explanation: str = ""
    maneuver: str | None = None
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "details", frozen(self.details))

    @property
    def name(self) -> str:
        """``effect on channel`` (or the effect alone), in words."""
        what = self.effect.replace("_", " ")
        return f"{what} on {self.channel}" if self.channel else what

    @property
    def size_text(self) -> str:
        """``value +- std unit`` as printed, or ``""`` without a value."""
        if self.value is None or not math.isfinite(self.value):
            return ""
        std = f" +- {self.std:.2g}" if self.std is not None and math.isfinite(self.std) else ""
        return f"{self.value:.4g}{std} {self.unit}".rstrip()

    @property
    def message(self) -> str:
        """The explanation, or the name and size where the file gives none."""
        return self.explanation or " ".join(s for s in (self.name, self.size_text) if s)

    @classmethod
    def from_dict(cls, doc: Any, where: str = "finding") -> Finding:
        """Read one finding object of a result file.

        Raises
        ------
        ValueError
            Naming `where` and the key: not an object, no ``effect`` name, a size that is
            not a number.
        """
        if not isinstance(doc, Mapping):
            raise ValueError(f"{where} must be an object with an 'effect' name, got "
                             f"{brief(doc)}")
        effect = doc.get("effect")
        if not isinstance(effect, str) or not effect:
            raise ValueError(f"{where} must have an 'effect' name, got {brief(effect)}")
        return cls(effect=effect, channel=_text(doc.get("channel"), where, "channel"),
                   value=_number(doc.get("value"), where, "value"),
                   std=_number(doc.get("std"), where, "std"),
                   unit=_text(doc.get("unit"), where, "unit") or "",
                   explanation=_text(doc.get("explanation"), where, "explanation") or "",
                   maneuver=_text(doc.get("maneuver"), where, "maneuver"),
                   details={k: v for k, v in doc.items() if k not in _CORE})

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of the result files (``maneuver`` only where there is one)."""
        out: dict[str, Any] = {"effect": self.effect, "channel": self.channel,
                               "value": self.value, "std": self.std, "unit": self.unit,
                               "explanation": self.explanation}
        if self.maneuver is not None:
            out["maneuver"] = self.maneuver
        out.update(self.details)
        return out


def read_findings(items: Any, where: str) -> tuple[Finding, ...]:
    """The findings of a result file's list `items` (``where``: the file and key).

    Raises
    ------
    ValueError
        When `items` is not a list, or one of its entries is not a finding.
    """
    if items is None:
        return ()
    if not isinstance(items, list):
        raise ValueError(f"{where} must be a list of findings, got {brief(items)}")
    return tuple(Finding.from_dict(e, f"{where}[{i}]") for i, e in enumerate(items))
