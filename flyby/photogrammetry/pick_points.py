"""The manual points of one tower photograph: the type the picks file holds.

A :class:`PhotoPicks` carries what an operator clicked in a photograph (with ``flyby pick``):
the fuselage tips, the reference point and marker lights, each ``[u, v]`` [px] (u to the
right, v down, (0, 0) the centre of the top-left pixel), and the standard deviation of a
pick. :func:`flyby.photogrammetry.photo_measure.measure_photo` lets them take precedence over
the automatic detection; the file they live in (``picks.json``) is read and written by
:mod:`flyby.io.picks`, which also exports these names.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from flyby.messages import brief

__all__ = ["PICK_STD_PX", "POINT_KINDS", "PhotoPicks", "pixel_point"]

#: Default standard deviation of a manual pick per image axis [px]: clicking on a zoomed
#: photograph places a point within about half a pixel.
PICK_STD_PX = 0.5
#: The aircraft points a photo may carry, in the order the picker offers them.
POINT_KINDS = ("nose", "tail", "reference")


def pixel_point(value: Any, where: str) -> np.ndarray:
    """`value` as a pixel ``[u, v]`` (ndarray (2,) float); ValueError naming `where` unless
    it is 2 finite numbers."""
    ok = (isinstance(value, (list, tuple, np.ndarray)) and len(value) == 2
          and all(isinstance(v, (int, float, np.floating, np.integer))
                  and not isinstance(v, bool) for v in value))
    uv = np.asarray(value, dtype=float) if ok else None
    if uv is None or not np.all(np.isfinite(uv)):
        raise ValueError(f"{where} must be a pixel [u, v] of 2 finite numbers, got "
                         f"{brief(value)}")
    return uv


@dataclass(frozen=True)
class PhotoPicks:
    """The manual points of one photograph (None: not picked).

    Attributes
    ----------
    file : str   the photo, as named in ``photos.csv``.
    nose_px, tail_px, reference_px : ndarray (2,) or None   [px].
    lights : dict of str to ndarray (2,)   light name to its image [px].
    pick_std_px : float   standard deviation of a pick per axis [px].
    picked_by, picked_at : str   who picked, and when (ISO 8601).
    """

    file: str
    nose_px: np.ndarray | None = None
    tail_px: np.ndarray | None = None
    reference_px: np.ndarray | None = None
    lights: dict[str, np.ndarray] = field(default_factory=dict)
    pick_std_px: float = PICK_STD_PX
    picked_by: str = ""
    picked_at: str = ""

    def __post_init__(self):
        if not isinstance(self.file, str) or not self.file:
            raise ValueError(f"file must be a non-empty photo name, got {brief(self.file)}")
        for kind in POINT_KINDS:
            v = getattr(self, f"{kind}_px")
            if v is not None:
                object.__setattr__(self, f"{kind}_px", pixel_point(v, f"{self.file}: {kind}_px"))
        if not isinstance(self.lights, Mapping):
            raise ValueError(f"{self.file}: lights must map light names to pixels, "
                             f"got {brief(self.lights)}")
        object.__setattr__(self, "lights", {str(k): pixel_point(v, f"{self.file}: light {k!r}")
                                            for k, v in self.lights.items()})
        s = self.pick_std_px
        if isinstance(s, bool) or not isinstance(s, (int, float)) or not 0 < s <= 100:
            raise ValueError(f"{self.file}: pick_std_px must be a pixel standard deviation "
                             f"in (0, 100], got {brief(s)}")
        object.__setattr__(self, "pick_std_px", float(s))

    def point(self, kind: str) -> np.ndarray | None:
        """The picked `kind` (``nose``, ``tail`` or ``reference``) [px], or None."""
        if kind not in POINT_KINDS:
            raise ValueError(f"kind must be one of {', '.join(POINT_KINDS)}, got {kind!r}")
        return getattr(self, f"{kind}_px")

    def with_point(self, kind: str, uv, *, picked_by: str = "", picked_at: str = ""
                   ) -> PhotoPicks:
        """Copy with `kind` placed at `uv` [px] (None removes it)."""
        self.point(kind)
        return replace(self, **{f"{kind}_px": None if uv is None else np.asarray(uv, float)},
                       picked_by=picked_by or self.picked_by, picked_at=picked_at
                       or self.picked_at)

    def with_light(self, name: str, uv, *, picked_by: str = "", picked_at: str = ""
                   ) -> PhotoPicks:
        """Copy with light `name` placed at `uv` [px] (None removes it)."""
        lights = dict(self.lights)
        if uv is None:
            lights.pop(name, None)
        else:
            lights[name] = np.asarray(uv, float)
        return replace(self, lights=lights, picked_by=picked_by or self.picked_by,
                       picked_at=picked_at or self.picked_at)

    @property
    def empty(self) -> bool:
        """No point picked."""
        return not self.lights and all(self.point(k) is None for k in POINT_KINDS)

    def to_dict(self) -> dict[str, Any]:
        """The photo's entry of ``picks.json``."""
        d: dict[str, Any] = {}
        for kind in POINT_KINDS:
            uv = self.point(kind)
            if uv is not None:
                d[f"{kind}_px"] = [round(float(c), 3) for c in uv]
        if self.lights:
            d["lights"] = {k: [round(float(c), 3) for c in v]
                           for k, v in sorted(self.lights.items())}
        d["pick_std_px"] = self.pick_std_px
        if self.picked_by:
            d["picked_by"] = self.picked_by
        if self.picked_at:
            d["picked_at"] = self.picked_at
        return d
