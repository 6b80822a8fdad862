"""The options of the output error method, grouped by what they are about.

:class:`ParameterSpace` (which parameters move, within what bounds), :class:`ResidualModel`
(the residuals' variances, Eq. 10, and what colours them) and :class:`StoppingRules` (when the
Gauss-Newton iteration stops), as :func:`flowangles.estimation.output_error.estimate_output_error`
takes them; :func:`grouped_options` builds them from the keywords of their fields, the form in
which the function has always taken them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields

import numpy as np

__all__ = ["ParameterSpace", "ResidualModel", "StoppingRules", "grouped_options"]


@dataclass(frozen=True)
class ParameterSpace:
    """Which parameters the fit moves, and within what.

    Attributes
    ----------
    names : sequence of str, optional
        Parameter names for messages and the result (default ``theta[i]``).
    free : ndarray of bool, shape (p,), optional
        Parameters to estimate (default all); the others stay at their start value.
    bounds : (lower, upper), optional
        Arrays of shape (p,), ``-inf``/``inf`` for none: bounded-variable Gauss-Newton.
    """

    names: Sequence[str] | None = None
    free: np.ndarray | None = None
    bounds: tuple | None = None


@dataclass(frozen=True)
class ResidualModel:
    """What the residuals are taken to be: their variances (Eq. 10) and what colours them.

    Attributes
    ----------
    R : ndarray, shape (m,), optional
        Fixed residual variances; default: estimated by relaxation.
    segments : sequence of (start, stop), optional
        Independent time segments for the residual correlations (taken from a
        :class:`BlockJacobian` when given; default one segment).
    colored : bool
        Correct the standard deviations for coloured residuals (Morelli & Klein).
    input_noise : callable, optional
        ``input_noise(theta, jac, w, free) -> (p, p)``: the middle matrix
        ``sum_s A(s) Sigma_n A(s)^T`` of noise on the model's inputs (see
        :mod:`flowangles.estimation.input_noise`). With it and ``colored``, ``std`` is the larger
        of the Morelli-Klein value and the model-based one (input noise plus the white floor of
        the residuals), see :func:`flowangles.estimation.residual_colour.combine_covariances`.
    """

    R: np.ndarray | None = None
    segments: Sequence[tuple[int, int]] | None = None
    colored: bool = True
    input_noise: Callable | None = None


@dataclass(frozen=True)
class StoppingRules:
    """When the iteration stops (see the module docstring): at most `max_iter` iterations;
    converged when the relative cost change is below `ftol` on `n_consecutive` successive
    iterations or every step below `xtol` Cramer-Rao standard deviations; a step is halved
    at most `max_halvings` times."""

    max_iter: int = 50
    ftol: float = 1e-6
    xtol: float = 1e-3
    n_consecutive: int = 2
    max_halvings: int = 10

    def __post_init__(self):
        if int(self.max_iter) < 1:
            raise ValueError(f"max_iter must be >= 1, got {self.max_iter!r}")
        object.__setattr__(self, "max_iter", int(self.max_iter))


_GROUPS = {"parameters": ParameterSpace, "residuals": ResidualModel, "stopping": StoppingRules}


def grouped_options(given: dict, keywords: dict) -> tuple:
    """(ParameterSpace, ResidualModel, StoppingRules): each as given, or built from the
    keywords of its fields (a group and one of its fields both given is an error)."""
    keywords = dict(keywords)
    out = []
    for arg, cls in _GROUPS.items():
        mine = {f.name: keywords.pop(f.name) for f in fields(cls) if f.name in keywords}
        if given[arg] is not None and mine:
            raise TypeError(f"estimate_output_error() got {arg}= and its field(s) "
                            f"{', '.join(mine)}: give one or the other")
        out.append(given[arg] if given[arg] is not None else cls(**mine))
    if keywords:
        raise TypeError("estimate_output_error() got an unexpected keyword argument "
                        f"{next(iter(keywords))!r}")
    return tuple(out)
