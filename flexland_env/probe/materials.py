"""Chassis and block materials: elastic constants, density and a Kelvin–Voigt loss time.

A :class:`Material` is an isotropic, linear-elastic (St.Venant–Kirchhoff at large
rotation) solid with a Kelvin–Voigt viscous part.  The viscous stress is
``loss_time * C : d(strain)/dt``: the same elasticity tensor ``C`` scaled by one
retardation time ``loss_time`` [s].  Under harmonic strain at angular frequency
``omega`` this has the loss factor (tan delta) ``omega * loss_time``.

Default loss times
------------------
The paper (Fig. 13e) shows material dissipation but gives no model or data, so the
presets take order-of-magnitude loss factors ``eta`` from material loss-coefficient
tables and convert them at the 1 Hz reference frequency at which dynamic mechanical
analysis (DMA, e.g. ASTM D4065 / ISO 6721) usually reports tan delta:
``loss_time = eta / (2 pi * 1 Hz)``.

* elastomers (silicone, vulcanised rubber, polyurethane): ``eta ~ 0.1``; Ashby's
  loss-coefficient chart (M. F. Ashby, *Materials Selection in Mechanical Design*)
  puts elastomers at 1e-2 .. 1, unfilled rubbers near 0.1 at room temperature;
  ``loss_time = 0.1 / (2 pi) s = 15.9 ms``;
* steel: ``eta ~ 1e-3`` (order of loss factor of steel in common structural-material
  tables, e.g. NPTEL course 112104040, lecture 9, table 9.1; Ashby gives 1e-4 .. 1e-3);
  ``loss_time = 1e-3 / (2 pi) s = 0.159 ms``.

These are defaults to be tuned against data; the loss factor of a Kelvin–Voigt solid
grows with frequency, so it over-damps the fastest (mesh-scale) modes.

Elastic constants: the paper's range 1 MPa (silicone) .. 300 GPa; steel 201 GPa with
Poisson ratio 0.28; the chassis Poisson ratio 0.4 (docs/DESIGN.md section 2).  Densities are
typical handbook values; the probe's chassis mass is fixed at 44 kg by
:mod:`flexland_env.probe.chassis`, independently of the preset density.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Material", "PRESETS", "material", "loss_time_from_loss_factor"]

DMA_REFERENCE_FREQUENCY = 1.0  # Hz, frequency at which the preset loss factors apply


def loss_time_from_loss_factor(loss_factor: float, frequency: float = DMA_REFERENCE_FREQUENCY) -> float:
    """Kelvin–Voigt retardation time [s] that has ``loss_factor`` at ``frequency`` [Hz]."""
    return loss_factor / (2.0 * math.pi * frequency)


def _check_range(field: str, value: float, low: float, high: float, low_open: bool = True, high_open: bool = True):
    ok_low = value > low if low_open else value >= low
    ok_high = value < high if high_open else value <= high
    if not (math.isfinite(value) and ok_low and ok_high):
        lo = "(" if low_open else "["
        hi = ")" if high_open else "]"
        shown = float(value) if isinstance(value, (int, float)) else value
        raise ValueError(f"{field} = {shown!r} is outside the allowed range {lo}{low}, {high}{hi}")


@dataclass(frozen=True)
class Material:
    """Isotropic Kelvin–Voigt solid.

    Attributes:
        name: label.
        young_modulus: E [Pa], > 0.
        poisson_ratio: nu [-], in (-1, 0.5).
        density: rho [kg/m^3], > 0.
        loss_time: Kelvin–Voigt retardation time tau [s], >= 0 (0 = purely elastic);
            viscous stress = tau * C : strain rate, loss factor = omega * tau.
    """

    name: str
    young_modulus: float
    poisson_ratio: float
    density: float
    loss_time: float = 0.0

    def __post_init__(self):
        _check_range("young_modulus", self.young_modulus, 0.0, math.inf)
        _check_range("poisson_ratio", self.poisson_ratio, -1.0, 0.5)
        _check_range("density", self.density, 0.0, math.inf)
        _check_range("loss_time", self.loss_time, 0.0, math.inf, low_open=False)

    def bending_stiffness(self, thickness: float) -> float:
        """Plate bending stiffness D = E h^3 / (12 (1 - nu^2)) [N m] for thickness h [m]."""
        _check_range("thickness", thickness, 0.0, math.inf)
        return self.young_modulus * thickness**3 / (12.0 * (1.0 - self.poisson_ratio**2))

    def membrane_stiffness(self, thickness: float) -> float:
        """Plane-stress membrane stiffness E h / (1 - nu^2) [N/m] for thickness h [m]."""
        _check_range("thickness", thickness, 0.0, math.inf)
        return self.young_modulus * thickness / (1.0 - self.poisson_ratio**2)


_ELASTOMER_TAU = loss_time_from_loss_factor(0.1)
_STEEL_TAU = loss_time_from_loss_factor(1e-3)

PRESETS: dict[str, Material] = {
    m.name: m
    for m in (
        Material("silicone_rubber", 1.0e6, 0.4, 1100.0, _ELASTOMER_TAU),
        Material("vulcanised_rubber", 10.0e6, 0.4, 1200.0, _ELASTOMER_TAU),
        Material("polyurethane", 100.0e6, 0.4, 1200.0, _ELASTOMER_TAU),
        Material("steel", 201.0e9, 0.28, 7850.0, _STEEL_TAU),
    )
}


def material(name_or_value: str | float | Material) -> Material:
    """Look up a material.

    Args:
        name_or_value: a preset name (``silicone_rubber``, ``vulcanised_rubber``,
            ``polyurethane``, ``steel``; case-insensitive, spaces or dashes allowed),
            a :class:`Material` (returned unchanged), or a Young's modulus [Pa]: an
            elastomer-like chassis material with nu = 0.4, density 1100 kg/m^3 and the
            elastomer loss time (the paper sweeps E from 1 MPa to 300 GPa).
    """
    if isinstance(name_or_value, Material):
        return name_or_value
    if isinstance(name_or_value, str):
        key = name_or_value.strip().lower().replace(" ", "_").replace("-", "_")
        if key not in PRESETS:
            raise ValueError(f"material = {name_or_value!r} is not a preset; allowed: {sorted(PRESETS)}")
        return PRESETS[key]
    if isinstance(name_or_value, bool) or not isinstance(name_or_value, (int, float)):
        raise TypeError(f"material = {name_or_value!r}: expected a preset name, a Material or a Young's modulus in Pa")
    e = float(name_or_value)
    return Material(f"E={e:.3g}Pa", e, 0.4, 1100.0, _ELASTOMER_TAU)
