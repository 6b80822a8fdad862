"""The estimators of the flow-angle calibration, generic over the model.

* :mod:`~flowangles.estimation.output_error` (maximum-likelihood output error, Eq. 6-10),
  :mod:`~flowangles.estimation.fit_options` (its options grouped) and
  :mod:`~flowangles.estimation.block_normal` (its normal equations in shared/local block form);
* the standard deviations: :mod:`~flowangles.estimation.residual_colour` (coloured residuals),
  :mod:`~flowangles.estimation.input_noise` (noise on the measured inputs),
  :mod:`~flowangles.estimation.imu_noise` (the noise floor of a reconstruction);
* what the data leave open: :mod:`~flowangles.estimation.residual_analysis` (residuals against
  the noise floor, score tests), :mod:`~flowangles.estimation.observability` (what the
  channels leave undetermined);
* :mod:`~flowangles.estimation.blas_threads` (the BLAS threads for a block of code).

Importable from here (each loaded on first use)::

    from flowangles.estimation import estimate_output_error, OutputErrorResult
    from flowangles.estimation import ParameterSpace, ResidualModel, StoppingRules
"""

from flyby._lazy import lazy_api

_API = {
    "estimate_output_error": "flowangles.estimation.output_error",
    "OutputErrorResult": "flowangles.estimation.output_error",
    "ParameterSpace": "flowangles.estimation.fit_options",
    "ResidualModel": "flowangles.estimation.fit_options",
    "StoppingRules": "flowangles.estimation.fit_options",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flowangles.estimation", _API, globals())
