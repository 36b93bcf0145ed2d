"""The stepping methods of the dynamics core, one module each, behind one interface (:mod:`.base`).

:data:`STEPPERS` maps a method's name to its class (as scipy's ``solve_ivp`` picks its ``OdeSolver`` from
``METHODS``): adding a method touches nothing but its module and this registry.

* ``symplectic_euler`` (:mod:`.kick_drift`): fixed-step kick-drift, explicit; hands the steps clear of the
  surface to a ``damped_kick`` when one is configured.
* ``rk45`` (:mod:`.rk45`): the paper's method, scipy's Dormand-Prince pair.
* ``implicit`` (:mod:`.implicit`): the stiff-stable theta scheme with Newton on the shell.
* ``damped_kick`` (:mod:`.damped_kick`): kick-drift with the shell's damping by backward Euler, clear of the
  surface; ``contact_damped_kick`` the same near and in contact, with kick-drift's contact law.
* ``rigid`` (:mod:`.rigid`): the rigid rung, the whole probe one rigid body.
* ``fast_flight`` (:mod:`.fast_flight`): the frozen probe as a rigid body while no point is near the surface.
* ``landers`` (:mod:`.landers`): N rigid-rung probes advanced in one compiled call (the env's backend).
"""

from .base import SimulationError, Stepper
from .damped_kick import ContactDampedKick, DampedKick
from .fast_flight import FastFlight
from .implicit import Implicit
from .kick_drift import SymplecticEuler
from .landers import Landers
from .rigid import RigidContact
from .rk45 import ScipyRK45

#: every stepping method by name.
STEPPERS = {cls.name: cls for cls in (SymplecticEuler, ScipyRK45, Implicit, DampedKick, ContactDampedKick,
                                      RigidContact, FastFlight, Landers)}

__all__ = ["STEPPERS", "SimulationError", "Stepper"]
