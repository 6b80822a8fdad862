"""flowangles: five-hole probe flow-angle calibration.

Flight-path reconstruction and the output error method (paper Eq. 4-10), the Kalman filter
and smoother on wind-box maneuvers (Eq. 11-12), the flight-test simulator that provides data
with known truth, and the diagnosis of model discrepancies.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]
