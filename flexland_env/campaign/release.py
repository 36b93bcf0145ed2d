"""A landing's start from its release parameters: the site, its local frame and the probe's initial state."""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from ..config import InitialConfig


def site_frame(surface, site: np.ndarray) -> np.ndarray:
    """The site frame (3, 3): rows tangent1, tangent2, normal of ``surface`` at ``site`` [m, body frame]."""
    q = surface.query(site)
    return np.stack([q.tangent1[0], q.tangent2[0], q.normal[0]])


def landing_site(surface, scene_site: np.ndarray, angle_deg: float, azimuth_deg: float) -> np.ndarray:
    """The surface point [m, body frame] ``angle_deg`` from ``scene_site`` (seen from the body's centre)
    towards ``azimuth_deg``, measured from the axis ``scene_site x e_x`` (``e_y`` near the x axis)."""
    if angle_deg == 0.0:
        return np.asarray(scene_site, dtype=float).copy()
    axis = scene_site / np.linalg.norm(scene_site)
    e1 = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    angle, azimuth = math.radians(angle_deg), math.radians(azimuth_deg)
    direction = math.cos(angle) * axis + math.sin(angle) * (math.cos(azimuth) * e1 + math.sin(azimuth) * e2)
    return surface.query(direction * np.linalg.norm(scene_site)).foot[0]


def release_state(p: dict, site: np.ndarray, frame: np.ndarray) -> InitialConfig:
    """The initial state of release parameters ``p`` (:data:`flexland_env.campaign.schema.RELEASE`) above
    ``site`` [m] of site ``frame`` (rows: tangent1, tangent2, normal in the body frame)."""
    t1, t2, n = frame
    position = site + p["release.height"] * n + p["release.x"] * t1 + p["release.y"] * t2
    velocity = np.array([p["release.vx"], p["release.vy"], p["release.vz"]]) @ frame
    tilt_axis = math.radians(p["attitude.tilt_axis"])
    local = (Rotation.from_rotvec(math.radians(p["attitude.tilt"]) * np.array([math.cos(tilt_axis),
                                                                             math.sin(tilt_axis), 0.0]))
             * Rotation.from_rotvec([0.0, 0.0, math.radians(p["attitude.yaw"])]))
    to_body = Rotation.from_matrix(np.column_stack([t1, t2, n]))  # site frame -> body frame
    x, y, z, w = (to_body * local).as_quat()
    rate = np.array([p["rate.x"], p["rate.y"], p["rate.z"]]) @ frame
    return InitialConfig(position=tuple(map(float, position)), velocity=tuple(map(float, velocity)),
                         attitude=tuple(map(float, np.array([w, x, y, z]) / math.hypot(w, x, y, z))),
                         angular_velocity=tuple(map(float, rate)))
