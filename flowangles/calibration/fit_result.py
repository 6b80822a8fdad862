"""What every flow-angle calibration of many maneuvers gives: the fit and the data it fitted.

:class:`ManeuverFit` holds the fields and accessors that the output error result
(:class:`~flowangles.calibration.calibrator.CalibrationResult`) and the two-step result
(:class:`~flowangles.calibration.two_step.TwoStepResult`) share, so that the report, the
result files and the plots read either one the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowangles.estimation.output_error import OutputErrorResult


@dataclass(frozen=True)
class ManeuverFit:
    """The fit of many maneuvers at once, and the samples it fitted.

    Attributes
    ----------
    estimation : OutputErrorResult
        The estimator's result over all its parameters.
    estimated : tuple of str
        Shared parameters that were estimated (Mach bands expanded: ``K_alpha_mach1`` ...).
    maneuver_names, outputs : tuple of str
    t : ndarray (N,)
        Concatenated sample times [s].
    segments : tuple of (int, int)
        Rows of each maneuver.
    measured : ndarray (N, m)
        Measured outputs (NaN where not recorded or not fitted).
    manufacturer : dict
        Manufacturer's ``K_alpha``, ``K_beta`` [1/deg] for comparison.
    mach : ndarray (N,)
        Mach number of each sample (NaN where it could not be had).
    reconstructed : dict of str to ndarray (N,)
        The reconstructed (or smoothed) flight at the final estimates: ``alpha``, ``beta``
        at the probe [rad] and more.
    per_maneuver : tuple of str
        Output biases estimated per maneuver.
    mach_bands : tuple of float or None
        The band edges used.
    """

    estimation: OutputErrorResult
    estimated: tuple
    maneuver_names: tuple
    outputs: tuple
    t: np.ndarray
    segments: tuple
    measured: np.ndarray
    manufacturer: dict
    mach: np.ndarray
    reconstructed: dict
    per_maneuver: tuple = ()
    mach_bands: tuple | None = None

    @property
    def success(self) -> bool:
        return self.estimation.success

    @property
    def message(self) -> str:
        return self.estimation.message

    def _index(self, name: str) -> int:
        try:
            return self.estimation.names.index(name)
        except ValueError:
            raise ValueError(f"name must be a parameter of the result, got {name!r}") from None

    def value(self, name: str) -> float:
        """Estimate of a parameter (``K_alpha``, or ``u0[maneuver]``)."""
        return float(self.estimation.params[self._index(name)])

    def std(self, name: str) -> float:
        """Standard deviation (corrected for coloured residuals) of a parameter."""
        return float(self.estimation.std[self._index(name)])
