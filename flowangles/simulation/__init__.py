"""The flight-test simulator: data with known truth, from a path independent of the estimators.

A 6-DOF aircraft (:mod:`~flowangles.simulation.aircraft`: trim, modes, flown by
:mod:`~flowangles.simulation.flight` through the pilot inputs of
:mod:`~flowangles.simulation.pilot_inputs`, in Dryden turbulence,
:mod:`~flowangles.simulation.turbulence`), recorded by the instrumentation's sensor models
(:mod:`~flowangles.simulation.sensors`: scale factors, biases, noise, delays, lags, vanes,
GPS), over the campaign of the paper (:mod:`~flowangles.simulation.campaign_program`) with
its tower flybys (:mod:`~flowangles.simulation.flyby_passes`,
:mod:`~flowangles.simulation.photos`); :mod:`~flowangles.simulation.simulator` runs it,
:mod:`~flowangles.simulation.config` holds its settings, :mod:`~flowangles.simulation.io`
writes the campaign folder and :mod:`~flowangles.simulation.plots` draws it.
:mod:`~flowangles.simulation.synthetic_fpr` is the other path: data of the estimator's own
flight-path reconstruction model, for the algebra tests it is good for.

Importable from here (each loaded on first use)::

    from flowangles.simulation import SimulationConfig, SensorEffects
    from flowangles.simulation import default_campaign, simulate_maneuvers
"""

from flyby._lazy import lazy_api

_API = {
    "SimulationConfig": "flowangles.simulation.config",
    "SensorEffects": "flowangles.simulation.sensors",
    "default_campaign": "flowangles.simulation.simulator",
    "simulate_maneuvers": "flowangles.simulation.simulator",
    "synthetic_campaign": "flowangles.simulation.synthetic_fpr",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flowangles.simulation", _API, globals())
