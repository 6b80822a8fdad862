"""The heights of ``flybys.csv`` against the site, before ``flyby static`` fits them.

``flybys.csv`` may come from ``flyby process`` or from elsewhere (another tool, a hand
edit), and a systematic mistake in it would give a position error with a verdict: every
height at -46 m (the runway elevation subtracted from heights already above it), the
columns ``height_m`` and ``x_m`` swapped, two photos of one pass 96 m apart averaged into
one point. :func:`check_flyby_rows`:

* flags a photo of status ``ok`` whose height is outside the credible
  :data:`flyby.photogrammetry.crosschecks.MIN_HEIGHT_M` -
  :data:`~flyby.photogrammetry.crosschecks.MAX_HEIGHT_M` (3-300 m: a tower flyby, above the
  runway), and refuses the file when most of them are (a mistake of the whole file, with what it
  looks like: swapped columns, the elevation subtracted);
* flags the photos of a pass that disagree (:func:`flyby.photogrammetry.crosschecks.heights_agree`,
the
  rule of ``flyby process``'s two-camera check): the photo that disagrees with all the
  others when there are three or more, else every photo of the pass.

A flagged photo keeps its row with the reason as status, so the pass is reported
("no height from any photo: ...") and left out of the fit, never averaged away.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from flyby.io.flybys_file import FlybyRow
from flyby.io.site import Site
from flyby.photogrammetry.crosschecks import MAX_HEIGHT_M, MIN_HEIGHT_M, heights_agree
from flyby.static.flyby_passes import group_passes

__all__ = ["PASS_GAP_S", "check_flyby_rows"]

PASS_GAP_S = 10.0
"""Photos closer in time than this share a pass (as
:func:`flyby.static.flyby_passes.build_pass_points` groups them) [s]."""


def _credible(h: float) -> bool:
    return MIN_HEIGHT_M <= h <= MAX_HEIGHT_M


def _looks_like(bad: Sequence[FlybyRow], site: Site) -> str:
    """What a file whose heights are mostly implausible looks like, or ``""``."""
    if all(math.isfinite(r.x_m) and _credible(r.x_m) for r in bad):
        return "; the columns height_m and x_m look swapped (x_m holds credible heights)"
    if all(_credible(r.height_m + site.runway_elevation_m) for r in bad):
        return (f"; height_m + the runway elevation ({site.runway_elevation_m:g} m) would be "
                "credible: was the elevation subtracted from heights already above the runway?")
    if all(_credible(r.height_m - site.runway_elevation_m) for r in bad):
        return ("; height_m - the runway elevation would be credible: are these heights above "
                "mean sea level?")
    return ""


def _range_flags(rows: list[FlybyRow], site: Site, path) -> list[FlybyRow]:
    ok = [r for r in rows if r.status == "ok"]
    bad = [r for r in ok if not _credible(r.height_m)]
    if bad and len(bad) * 2 > len(ok):
        first = bad[0]
        line = f", line {first.line}" if first.line else ""
        raise ValueError(f"{path}{line}: {len(bad)} of the {len(ok)} heights are outside the "
                         f"{MIN_HEIGHT_M:g}-{MAX_HEIGHT_M:g} m above the runway of a tower "
                         f"flyby (photo {first.file!r}: height_m = {first.height_m:g} m)"
                         f"{_looks_like(bad, site)}")
    out = []
    for r in rows:
        if r.status == "ok" and not _credible(r.height_m):
            r = replace(r, status=f"height {r.height_m:.6g} m is outside the credible "
                                  f"{MIN_HEIGHT_M:g}-{MAX_HEIGHT_M:g} m")
        out.append(r)
    return out


def _pass_flags(rows: list[FlybyRow]) -> list[FlybyRow]:
    labels = group_passes([r.time for r in rows], PASS_GAP_S)
    out = list(rows)
    for k in np.unique(labels):
        idx = [i for i in np.flatnonzero(labels == k) if rows[i].status == "ok"]
        if len(idx) < 2:
            continue
        worst: dict[int, tuple[float, float, int]] = {}
        n_bad = dict.fromkeys(idx, 0)
        for a in idx:
            for b in idx:
                if b <= a:
                    continue
                ra, rb = rows[a], rows[b]
                agree, lim = heights_agree(ra.height_m, ra.height_std_m, rb.height_m,
                                           rb.height_std_m, rb.time - ra.time)
                if agree:
                    continue
                dh = abs(ra.height_m - rb.height_m)
                for i, j in ((a, b), (b, a)):
                    n_bad[i] += 1
                    if dh > worst.get(i, (0.0, 0.0, -1))[0]:
                        worst[i] = (dh, lim, j)
        if not worst:
            continue
        odd = [i for i in idx if n_bad[i] == len(idx) - 1]
        flagged = odd if len(idx) >= 3 and len(odd) == 1 else list(worst)
        for i in flagged:
            dh, lim, j = worst[i]
            out[i] = replace(rows[i], status=f"disagrees with {rows[j].file} of its pass "
                                             f"({dh:.1f} m apart, more than {lim:.1f} m)")
    return out


def check_flyby_rows(rows: Sequence[FlybyRow], site: Site, path: str | os.PathLike
                     ) -> list[FlybyRow]:
    """`rows` with the photos whose heights cannot be used flagged (see the module).

    Raises
    ------
    ValueError
        Naming `path` and the first line, when most heights are outside the credible range.
    """
    return _pass_flags(_range_flags(list(rows), site, path))
