"""Kirchhoff plates with the Koiter bending against the classical solutions (Timoshenko & Woinowsky-Krieger),
the clamp as a support, and the point-loaded dome against Reissner.

Measured numbers behind the bounds: ``python scripts/shell_checks.py --plates --no-strips`` (docs/SHELL.md).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexland_env.probe.materials import Material, material
from flexland_env.probe.plates import dome_check, plate_check, plate_coefficient
from flexland_env.probe.shell import DiscreteShell
from flexland_env.probe.structure import ShellStructure, strip_mesh

SQUARE_MESHES = ("uniform", "checkerboard", "crossed")


def test_reference_coefficients_match_the_tables():
    """Navier's series against the book's tables (0.00406 and 0.01160), the circular closed forms."""
    assert plate_coefficient("square", "simple", "uniform", 0.3) == pytest.approx(0.00406, abs=5e-6)
    assert plate_coefficient("square", "simple", "point", 0.3) == pytest.approx(0.01160, abs=5e-6)
    assert plate_coefficient("circle", "clamped", "uniform", 0.3) == 1.0 / 64.0
    assert plate_coefficient("circle", "simple", "uniform", 0.3) == pytest.approx(5.3 / 1.3 / 64.0)
    assert plate_coefficient("circle", "clamped", "point", 0.3) == pytest.approx(1.0 / (16.0 * math.pi))


def _errors(shape, support, load, mesh, ns, midedge="director"):
    return [plate_check(shape, support, load, mesh, n, "koiter", midedge).error for n in ns]


@pytest.mark.parametrize("load, goal", [("uniform", 0.02), ("point", 0.05)])
def test_simply_supported_circle_on_the_ring_mesh_meets_the_goal_and_converges(load, goal):
    """Ring mesh, edges R/5 and R/10 (a twentieth of the diameter): +2.2 % / +0.54 % uniform, +9.2 % / +2.8 %
    point (the hinge model: +69 % and +63 %, not converging)."""
    errors = _errors("circle", "simple", load, "ring", (5, 10))
    assert abs(errors[1]) < goal and abs(errors[1]) < abs(errors[0]) / 2.5, errors


@pytest.mark.parametrize("mesh", SQUARE_MESHES)
def test_simply_supported_square_meets_the_goal_on_every_diagonal_pattern(mesh):
    """Square, 10 and 20 cells per side: uniform +3.3 % -> +0.83 % (all one way), +0.80 % (union jack),
    +0.62 % (crossed); point within 5 % at 20 cells; second order."""
    for load, goal in (("uniform", 0.02), ("point", 0.05)):
        errors = _errors("square", "simple", load, mesh, (10, 20))
        assert abs(errors[1]) < goal and abs(errors[1]) < abs(errors[0]) / 2.5, (load, errors)


def test_average_normals_do_not_converge_on_the_union_jack_mesh():
    """The average-normal variant: about -39 % on the union-jack square, unchanged under refinement."""
    errors = _errors("square", "simple", "uniform", "checkerboard", (10, 20), midedge="average")
    assert errors[0] < -0.3 and errors[1] < -0.3, errors


@pytest.mark.parametrize("load, goal", [("uniform", 0.02), ("point", 0.05)])
def test_clamped_circle_converges_at_second_order(load, goal):
    """Clamped ring-mesh circle at R/10 and R/20: +3.6 % -> +0.89 % uniform, +6.9 % -> +2.1 % point."""
    errors = _errors("circle", "clamped", load, "ring", (10, 20))
    assert 0.0 < errors[1] < goal and errors[1] < errors[0] / 3.0, errors


@pytest.mark.parametrize("mesh", SQUARE_MESHES)
def test_clamped_square_converges_at_second_order(mesh):
    """Clamped square, 10 and 20 cells: the error falls by about 4 per halving on each pattern (measured
    +21 % -> +5.6 % all one way, uniform load); it is within the goals from 40 cells on (docs/SHELL.md)."""
    errors = _errors("square", "clamped", "uniform", mesh, (10, 20))
    assert 0.0 < errors[1] < errors[0] / 3.5, errors


def test_a_pinned_ghost_ring_is_not_a_clamp():
    """The ghost ring moves the clamp outward by up to a cell: +27 % at R/10 against +3.6 % for the clamp."""
    ghost = plate_check("circle", "ghost_ring", "uniform", "ring", 10, "koiter", "director").error
    clamp = plate_check("circle", "clamped", "uniform", "ring", 10, "koiter", "director").error
    assert ghost > 0.15 and ghost > 4.0 * clamp > 0.0, (ghost, clamp)


def test_clamp_holds_the_displacements_and_the_boundary_rotation():
    """A clamped cantilever strip (true clamp at x = 0, tip line load, Poisson's ratio 0: the Koiter energy has the
    anticlastic relaxation, so a narrow strip with nu > 0 sits between D b and E I) against P L^3 / (3 E I); its
    clamped edge directors are out of the unknowns; the hinge shell refuses to clamp."""
    steel = material("steel")
    mat = Material("steel_nu0", steel.young_modulus, 0.0, steel.density)
    v, t = strip_mesh(1.0, 0.1, 40, 4)
    shell = DiscreteShell(v, t, mat, 0.01, bending="koiter")
    structure = ShellStructure(shell)
    root = np.flatnonzero(v[:, 0] == 0.0)
    clamped = structure.clamp(root)
    assert len(clamped) == 4 and structure.fixed_directors[clamped].all()
    assert structure.fixed[root].all()
    tip = np.flatnonzero(v[:, 0] == 1.0)
    stiffness = mat.bending_stiffness(0.01) * 0.1
    load = 1e-3 * 3.0 * stiffness
    weights = np.r_[0.5, np.ones(3), 0.5] / 4.0
    structure.add_load(tip, -load * weights[:, None] * np.array([0.0, 0.0, 1.0]))
    w = -structure.solve_static().displacements[tip, 2].mean()
    assert w == pytest.approx(1e-3, rel=0.02)
    with pytest.raises(ValueError, match="no boundary edge joins two of the given vertices"):
        ShellStructure(shell).clamp([v.shape[0] // 2])
    with pytest.raises(ValueError, match="clamp needs a shell with bending='koiter'"):
        ShellStructure(DiscreteShell(v, t, mat, 0.01)).clamp(root)


def test_the_domes_point_load_stiffness_with_koiter_bending_approaches_reissners():
    """The 0.3 m dome at 0.06 and 0.04 m edges, director variant: 0.833, 0.900, 0.938 (0.03 m) of Reissner,
    rising at first order (tests/test_dome.py holds the hinge model's: 0.896, 0.912 at 0.04, 0.03 m)."""
    ratios = [dome_check(edge, "koiter", "director").ratio for edge in (0.06, 0.04)]  # measured 0.833, 0.900
    assert ratios[0] < ratios[1] < 1.0 and abs(ratios[1] - 1.0) < 0.12, ratios
