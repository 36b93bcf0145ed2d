"""The probe as arrays for the dynamics core: mass points, shell rest data, rigid blocks, contact.

Mass points: the chassis mesh vertices (indices 0..nv-1, in the probe frame: mid-surface in
the x-y plane, +z up) and, with rigid blocks, one point per block for the block's own mass
(indices nv..nv+B-1, at the steel cylinder's centre of mass; it carries gravity and the jet,
never contact). A point is either free (``point_block = -1``: its own position and velocity
are integrated) or bound to block b (``point_block = b``: its position is the block pose
applied to ``point_offset``, its force goes into the block's force and torque).

Rigid block b (``blocks="rigid"``): a rigid body made of the steel cylinder (74/3 kg) and the
chassis vertices inside its footprint; mass, centre of mass and principal inertia are those
of that union; its frame is the principal frame (``block_rest_attitude`` turns the probe frame
into it). With ``blocks="shell"`` (the paper's way) there are no rigid bodies: the footprint
triangles are steel shell and the block masses are lumped on the footprint vertices.

Contact: every chassis vertex is a contact point whose contact surface lies
``contact_offset`` below it along the surface normal: half the chassis thickness for chassis
vertices, down to the block's bottom (it protrudes below the chassis) for footprint vertices.
``contact_mass`` is the mass a point's normal damper acts on (``contact.damping_mass: shared``: its own mass;
for a footprint point of a rigid block, the block's mass shared over its footprint points, equally under
``contact.law: per_point``, by vertex area under ``area``; ``point``: its own lumped mass, the chassis' plus
the block's lumped on the footprint vertices), ``e_star`` the Hertz modulus against the regolith,
``contact_weight`` the factor on its Hertz spring (``per_point``: 1; ``area``: its lumped vertex area over
``contact.reference_area``, :mod:`flexland_env.contact`).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..config import ProbeConfig
from ..contact import ContactParameters, effective_modulus
from ..rotations import quaternion_from_matrix
from .chassis import Chassis, make_chassis
from .materials import PRESETS, Material, material
from .shell import DiscreteShell


def chassis_material(config: ProbeConfig) -> Material:
    """The chassis material: preset or modulus, with the config's overrides applied."""
    base = material(config.material)
    overrides = {name: getattr(config, name) for name in ("young_modulus", "poisson_ratio", "loss_time")
                 if getattr(config, name) is not None}
    return dataclasses.replace(base, **overrides) if overrides else base


@dataclasses.dataclass
class ProbeModel:
    """Arrays of the probe for the dynamics core (SI units; see the module docstring)."""

    config: ProbeConfig
    chassis: Chassis
    shell: DiscreteShell
    material: Material
    point_mass: np.ndarray  # (np,) kg
    point_block: np.ndarray  # (np,) int64, -1 free
    rest_position: np.ndarray  # (np, 3) m, probe frame
    point_offset: np.ndarray  # (np, 3) m, block frame (bound points) or probe frame rest position (free)
    contact_offset: np.ndarray  # (np,) m, < 0: not a contact point
    contact_mass: np.ndarray  # (np,) kg
    e_star: np.ndarray  # (np,) Pa
    contact_weight: np.ndarray  # (np,) dimensionless, the factor on each point's Hertz spring
    block_mass: np.ndarray  # (B,) kg
    block_inertia: np.ndarray  # (B, 3) kg m^2, principal moments
    block_rest_centre: np.ndarray  # (B, 3) m, probe frame
    block_rest_attitude: np.ndarray  # (B, 4) probe frame -> block principal frame
    jet_point: np.ndarray  # (B, k) int64, points sharing block b's jet force
    jet_weight: np.ndarray  # (B, k) weights summing to 1 over each row

    @property
    def n_vertices(self) -> int:
        return len(self.chassis.vertices)

    @property
    def n_points(self) -> int:
        return len(self.point_mass)

    @property
    def n_blocks(self) -> int:
        return len(self.block_mass)

    @property
    def total_mass(self) -> float:
        return math.fsum(self.point_mass)


def _steel_footprint_materials(chassis: Chassis, chassis_mat: Material) -> list[Material]:
    mats = [chassis_mat] * len(chassis.triangles)
    for triangles in chassis.block_triangles:
        for t in triangles:
            mats[t] = PRESETS["steel"]
    return mats


def contact_areas(shell: DiscreteShell, chassis: Chassis) -> np.ndarray:
    """The chassis surface [m^2] each vertex stands for in contact (n,), summing to the mesh's area: on a block's
    footprint, whose contact is the block's flat bottom, the bottom's area pi r_b^2 shared over the footprint's
    vertices by their lumped areas (a third of their triangles' rest areas); the rest of the mesh's area over
    the other vertices by theirs."""
    nv = len(chassis.vertices)
    area = np.bincount(shell.triangles.ravel(), np.repeat(shell.rest_areas / 3.0, 3), minlength=nv)
    bottom = math.pi * chassis.block_radius**2
    rest = np.ones(nv, dtype=bool)
    rest[np.concatenate(chassis.block_vertices)] = False
    area[rest] *= (area.sum() - bottom * len(chassis.block_vertices)) / area[rest].sum()
    for footprint in chassis.block_vertices:
        area[footprint] *= bottom / area[footprint].sum()
    return area


def build_probe_model(config: ProbeConfig, contact: ContactParameters) -> ProbeModel:
    """Build the probe's arrays from its scene section and the contact constants."""
    chassis = make_chassis(edge_length=config.edge_length, dome_height=config.dome_height or 0.0)
    chassis_mat = chassis_material(config)
    steel = PRESETS["steel"]
    rigid = config.blocks == "rigid"
    mats = chassis_mat if rigid else _steel_footprint_materials(chassis, chassis_mat)
    shell = DiscreteShell(chassis.vertices, chassis.triangles, mats, config.thickness, curvature=config.curvature,
                          bending=config.bending, midedge=config.midedge)

    nv, n_blocks = len(chassis.vertices), len(chassis.block_masses)
    h = config.thickness
    protrusion = max(chassis.block_height - h, 0.0)  # the block's bottom lies below the chassis
    # the cylinder's top is flush with the chassis top (of thickness h, not the chassis' default)
    cylinder_centres = chassis.block_centres.copy()
    cylinder_centres[:, 2] += 0.5 * (h - chassis.thickness)

    contact_offset = np.full(nv, 0.5 * h)
    e_chassis = effective_modulus(contact.regolith_young_modulus, contact.regolith_poisson_ratio,
                                  chassis_mat.young_modulus, chassis_mat.poisson_ratio)
    e_steel = effective_modulus(contact.regolith_young_modulus, contact.regolith_poisson_ratio,
                                steel.young_modulus, steel.poisson_ratio)
    e_star = np.full(nv, e_chassis)
    for footprint in chassis.block_vertices:
        contact_offset[footprint] = 0.5 * h + protrusion
        e_star[footprint] = e_steel
    area_law = contact.law == "area"
    vertex_area = contact_areas(shell, chassis)
    contact_weight = vertex_area / contact.reference_area if area_law else np.ones(nv)
    lumped_mass = chassis.chassis_masses + chassis.block_vertex_masses  # the paper's mass points

    if not rigid:
        jet_point = np.array([np.asarray(f) for f in _equal_width(chassis.block_vertices)])
        jet_weight = _row_weights(jet_point, lumped_mass)
        return ProbeModel(
            config=config, chassis=chassis, shell=shell, material=chassis_mat, point_mass=lumped_mass,
            point_block=np.full(nv, -1, dtype=np.int64), rest_position=chassis.vertices.copy(),
            point_offset=chassis.vertices.copy(),
            contact_offset=contact_offset, contact_mass=lumped_mass.copy(), e_star=e_star,
            contact_weight=contact_weight,
            block_mass=np.zeros(0), block_inertia=np.zeros((0, 3)), block_rest_centre=np.zeros((0, 3)),
            block_rest_attitude=np.zeros((0, 4)), jet_point=jet_point, jet_weight=jet_weight,
        )

    n_points = nv + n_blocks
    point_mass = np.concatenate([chassis.chassis_masses, chassis.block_masses])
    point_block = np.full(n_points, -1, dtype=np.int64)
    rest = np.concatenate([chassis.vertices, cylinder_centres])
    point_offset = rest.copy()
    contact_offset = np.concatenate([contact_offset, np.full(n_blocks, -1.0)])
    e_star = np.concatenate([e_star, np.zeros(n_blocks)])
    contact_weight = np.concatenate([contact_weight, np.zeros(n_blocks)])
    shared = contact.damping_mass == "shared"
    contact_mass = point_mass.copy() if shared else np.concatenate([lumped_mass, chassis.block_masses])
    block_mass = np.empty(n_blocks)
    block_inertia = np.empty((n_blocks, 3))
    block_centre = np.empty((n_blocks, 3))
    block_attitude = np.empty((n_blocks, 4))
    for b, footprint in enumerate(chassis.block_vertices):
        members = np.concatenate([footprint, [nv + b]])
        point_block[members] = b
        m = point_mass[members]
        mass = m.sum()
        centre = (m[:, None] * rest[members]).sum(axis=0) / mass
        d = rest[members] - centre
        # points' inertia about the union's centre, plus the cylinder's own inertia
        inertia = (m[:, None, None] * ((d * d).sum(axis=1)[:, None, None] * np.eye(3) - d[:, :, None] * d[:, None, :])).sum(axis=0)
        inertia += chassis.block_inertia
        moments, axes = np.linalg.eigh(inertia)
        if np.linalg.det(axes) < 0:
            axes[:, 0] = -axes[:, 0]
        block_mass[b], block_inertia[b], block_centre[b] = mass, moments, centre
        block_attitude[b] = quaternion_from_matrix(axes)  # block frame -> probe frame
        point_offset[members] = d @ axes  # offsets in the block's principal frame
        if shared:
            area = vertex_area[footprint]
            contact_mass[footprint] = mass * area / area.sum() if area_law else mass / len(footprint)
    return ProbeModel(
        config=config, chassis=chassis, shell=shell, material=chassis_mat, point_mass=point_mass,
        point_block=point_block, rest_position=rest, point_offset=point_offset, contact_offset=contact_offset,
        contact_mass=contact_mass, e_star=e_star, contact_weight=contact_weight, block_mass=block_mass,
        block_inertia=block_inertia,
        block_rest_centre=block_centre, block_rest_attitude=block_attitude,
        jet_point=np.arange(nv, nv + n_blocks, dtype=np.int64)[:, None], jet_weight=np.ones((n_blocks, 1)),
    )


def _equal_width(groups) -> list[np.ndarray]:
    """Pad index groups to one width by repeating their first entry (weights then drop it)."""
    width = max(len(g) for g in groups)
    return [np.concatenate([g, np.full(width - len(g), g[0])]).astype(np.int64) for g in groups]


def _row_weights(points: np.ndarray, masses: np.ndarray) -> np.ndarray:
    """Mass-proportional weights per row, each distinct point counted once."""
    weights = np.zeros(points.shape)
    for b, row in enumerate(points):
        _, first = np.unique(row, return_index=True)
        weights[b, first] = masses[row[first]]
        weights[b] /= weights[b].sum()
    return weights
