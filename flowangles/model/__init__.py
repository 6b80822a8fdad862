"""The models of the flow-angle calibration: arrays in, arrays out (no estimation, no files).

* :mod:`~flowangles.model.rotations` (quaternions, rotation matrices, Euler angles),
  :mod:`~flowangles.model.kinematics` (the rigid-body kinematics driven by measured
  accelerations and rates), :mod:`~flowangles.model.kinematic_equations` (the equations and
  the ``Conventions``: g, the sideslip definition);
* :mod:`~flowangles.model.probe` (the five-hole probe and vanes, Eq. 3-5 and 11-12),
  :mod:`~flowangles.model.delays` (time delays, Eq. 9);
* :mod:`~flowangles.model.fpr_model` (the flight-path reconstruction plus probe equations of
  many maneuvers, the model the output error method fits), :mod:`~flowangles.model.fpr_settings`
  (its sensor installation and options, grouped), :mod:`~flowangles.model.fpr_parameters`
  (its parameter vector and start), :mod:`~flowangles.model.fpr_outputs` (its output
  equations, Eq. 5 and 9, and their sensitivities) and
  :mod:`~flowangles.model.fpr_layout` (its parameters' names, units and start values),
  :mod:`~flowangles.model.jacobian` (its sensitivities as blocks: shared and per maneuver),
  :mod:`~flowangles.model.maneuver_channels` (a maneuver's channels and the fitted outputs,
  checked and prepared for it);
* :mod:`~flowangles.model.savitzky_golay` (smoothing and differentiation of sampled signals).

Importable from here (each loaded on first use)::

    from flowangles.model import FprModel, SensorInstallation, FprOptions, DelaySettings
    from flowangles.model import AirDataCorrections, reconstruct, angles_from_pressures
"""

from flyby._lazy import lazy_api

_API = {
    "FprModel": "flowangles.model.fpr_model",
    "SensorInstallation": "flowangles.model.fpr_settings",
    "FprOptions": "flowangles.model.fpr_settings",
    "DelaySettings": "flowangles.model.fpr_settings",
    "DynamicPressureInput": "flowangles.model.fpr_settings",
    "LocalTerms": "flowangles.model.fpr_settings",
    "AirDataCorrections": "flowangles.model.maneuver_channels",
    "correct_pdyn": "flowangles.model.maneuver_channels",
    "correct_static": "flowangles.model.maneuver_channels",
    "Conventions": "flowangles.model.kinematic_equations",
    "DEFAULT_CONVENTIONS": "flowangles.model.kinematic_equations",
    "FlightPath": "flowangles.model.kinematics",
    "flight_path": "flowangles.model.kinematics",
    "reconstruct": "flowangles.model.kinematics",
    "angles_from_pressures": "flowangles.model.probe",
    "vane_angle": "flowangles.model.probe",
    "DelayOperator": "flowangles.model.delays",
    "delay_signal": "flowangles.model.delays",
    "savgol_filter": "flowangles.model.savitzky_golay",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flowangles.model", _API, globals())
