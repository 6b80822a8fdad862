"""Validation of the options of the flow-angle calibration: which parameters to estimate.

The checks of the channels (:func:`check_maneuver`, :func:`select_outputs`, :func:`mach_of`
...) are the model's (:mod:`flowangles.model.maneuver_channels`) and are re-exported here.

Every bad input raises a ValueError that names the maneuver, the channel or the option and
what was received.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from flowangles.model.fpr_layout import (
    INPUT_SCALES,
    NEEDS,
    OUTPUTS,
    band_of,
    is_model_parameter,
)
from flowangles.model.maneuver_channels import (  # the model's checks, re-exported here
    check_maneuver,
    correct_pdyn,
    default_estimate,
    mach_of,
    select_outputs,
    vector3,
)

__all__ = ["check_estimate", "check_maneuver", "correct_pdyn", "default_estimate", "mach_of",
           "select_outputs", "vector3"]


def check_estimate(estimate: Sequence[str], outputs: Sequence[str], mach_bands) -> None:
    """Names of `estimate` known to the model and acting on one of `outputs`."""
    for p in estimate:
        if not (is_model_parameter(p) or p in INPUT_SCALES):
            raise ValueError(f"estimate: unknown parameter {p!r}; known: the contract's names, "
                             f"tau_<channel> for {OUTPUTS}, K_alpha_mach<n> with Mach bands, "
                             f"the input scale factors {', '.join(INPUT_SCALES)}")
        band = band_of(p)
        if band is not None:
            raise ValueError(f"estimate: {p!r} is made from 'K_{p.split('_')[1]}' by "
                             "mach_bands (--mach-bands); name the base parameter")
        need = NEEDS.get(p, p[4:] if p.startswith("tau_") else None)
        if need and not set(need.split("|")) & set(outputs):
            raise ValueError(f"estimate: parameter {p!r} needs output channel {need!r}, which "
                             f"is not among the outputs {tuple(outputs)}")
    if len(set(estimate)) != len(estimate):
        dup = sorted({p for p in estimate if list(estimate).count(p) > 1})
        raise ValueError(f"estimate names {dup} more than once")
    if mach_bands is not None:
        e = np.asarray(mach_bands, dtype=float)
        if e.ndim != 1 or e.size == 0 or not np.all(np.isfinite(e)) or np.any(e <= 0) or \
                np.any(e >= 2) or np.any(np.diff(e) <= 0):
            raise ValueError(f"mach_bands must be increasing Mach numbers in (0, 2), got "
                             f"{mach_bands!r}")
        if not {"K_alpha", "K_beta"} & set(estimate):
            raise ValueError("mach_bands split K_alpha/K_beta by Mach, but neither is "
                             f"estimated (estimate: {list(estimate)})")
