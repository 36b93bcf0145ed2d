"""Landing dynamics: state, forces in the rotating frame, steppers, ledger, metrics, simulator."""

from .steppers.base import SimulationError
from .simulator import Simulator

__all__ = ["SimulationError", "Simulator"]
