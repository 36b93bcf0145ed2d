"""The energy ledger (docs/DESIGN.md section 2), in the rotating body frame.

Mechanical energy E = kinetic (relative to the rotating frame) + membrane + bending +
gravitational + centrifugal + contact springs. The Jacobi integral of a uniformly rotating
frame makes E change only by what the non-conservative forces do:

    E(t) - E(0) = W_jets - D_material - D_collision - D_flight - D_scheme

with D_material the Kelvin-Voigt dissipation (integrated power, >= 0) and D_collision the
energy the contact forces took out: minus their work, minus the change of the energy stored
in the contact springs (normal damping and friction, and the spring energy lost when a point
leaves while still pressed), and D_flight the vibration kinetic energy the fast path in flight
removed when it froze the probe's shape (:mod:`flexland_env.dynamics.steppers.fast_flight`), and D_scheme the kinetic
energy the damped kick's backward-Euler damping stage took beyond the material's own dissipation
function, its numerical dissipation (:mod:`flexland_env.dynamics.steppers.damped_kick`). ``balance`` is
the left side minus the right side; it is the integration error and must stay within the
integrator's tolerance.
"""

from __future__ import annotations

import dataclasses


def mechanical_energy(energies) -> float:
    """E [J] from the right-hand side's energies (kinetic, membrane, bending, gravitational, centrifugal, contact
    springs, in this order: :data:`flexland_env.dynamics.forces.N_ENERGIES` of them), summed in that order."""
    kinetic, membrane, bending, gravitational, centrifugal, contact_spring = (float(e) for e in energies[:6])
    return kinetic + membrane + bending + gravitational + centrifugal + contact_spring


@dataclasses.dataclass(frozen=True)
class EnergyLedger:
    """Ledger terms [J] at one instant (see the module docstring)."""

    time: float
    kinetic: float
    membrane: float
    bending: float
    gravitational: float
    centrifugal: float
    contact_spring: float
    material_dissipation: float
    collision_dissipation: float
    jet_work: float
    initial_energy: float
    flight_freeze: float = 0.0
    scheme_dissipation: float = 0.0

    @property
    def mechanical(self) -> float:
        """E: kinetic + membrane + bending + gravitational + centrifugal + contact springs [J]."""
        return mechanical_energy((self.kinetic, self.membrane, self.bending, self.gravitational, self.centrifugal,
                                  self.contact_spring))

    @property
    def balance(self) -> float:
        """E(t) - E(0) - (W_jets - D_material - D_collision - D_flight - D_scheme) [J]: zero for exact integration."""
        return (self.mechanical - self.initial_energy
                - (self.jet_work - self.material_dissipation - self.collision_dissipation - self.flight_freeze
                   - self.scheme_dissipation))

    def as_dict(self) -> dict:
        out = dataclasses.asdict(self)
        out.update(mechanical=self.mechanical, balance=self.balance)
        return out
