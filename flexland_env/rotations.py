"""Rotations and rigid-body kernels: quaternions, rotation matrices and Euler's equations of the mass blocks.

Conventions: a unit quaternion q = (w, x, y, z) maps block-frame vectors to the asteroid
body frame, R(q) b. A block's angular velocity is kept as its ABSOLUTE (inertial) angular
velocity expressed in the block frame, so Euler's equations hold without fictitious torques;
the rate relative to the rotating asteroid frame is that minus the frame's spin, both in the
block frame. Units SI.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def quaternion_to_matrix(q, out):
    """Rotation matrix (3,3) of the unit quaternion ``q`` (w, x, y, z), written into ``out``."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[0, 1] = 2.0 * (x * y - w * z)
    out[0, 2] = 2.0 * (x * z + w * y)
    out[1, 0] = 2.0 * (x * y + w * z)
    out[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[1, 2] = 2.0 * (y * z - w * x)
    out[2, 0] = 2.0 * (x * z - w * y)
    out[2, 1] = 2.0 * (y * z + w * x)
    out[2, 2] = 1.0 - 2.0 * (x * x + y * y)


@njit(cache=True)
def rotate_quaternion(q, rate, dt):
    """Advance ``q`` in place by the block-frame angular rate ``rate`` (3,) [rad/s] over ``dt`` [s].

    q <- q * exp(rate dt / 2): exact for a rate constant over the step; renormalised.
    """
    angle = math.sqrt(rate[0] ** 2 + rate[1] ** 2 + rate[2] ** 2) * dt
    if angle < 1e-12:
        s = 0.5 * dt  # sin(angle/2)/|rate| -> dt/2
        c = 1.0
    else:
        s = math.sin(0.5 * angle) / (angle / dt)
        c = math.cos(0.5 * angle)
    bx, by, bz = rate[0] * s, rate[1] * s, rate[2] * s
    w, x, y, z = q[0], q[1], q[2], q[3]
    q[0] = w * c - x * bx - y * by - z * bz
    q[1] = w * bx + x * c + y * bz - z * by
    q[2] = w * by - x * bz + y * c + z * bx
    q[3] = w * bz + x * by - y * bx + z * c
    norm = math.sqrt(q[0] ** 2 + q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    for k in range(4):
        q[k] /= norm


@njit(cache=True)
def euler_rate(inertia, omega, torque, out):
    """Angular acceleration I^-1 (tau - omega x I omega) for a diagonal block-frame inertia.

    ``inertia`` (3,) principal moments [kg m^2], ``omega`` (3,) absolute rate [rad/s] and
    ``torque`` (3,) [N m], both in the block frame; ``out`` (3,) [rad/s^2].
    """
    l0, l1, l2 = inertia[0] * omega[0], inertia[1] * omega[1], inertia[2] * omega[2]
    out[0] = (torque[0] - (omega[1] * l2 - omega[2] * l1)) / inertia[0]
    out[1] = (torque[1] - (omega[2] * l0 - omega[0] * l2)) / inertia[1]
    out[2] = (torque[2] - (omega[0] * l1 - omega[1] * l0)) / inertia[2]


def quaternion_from_matrix(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a proper rotation matrix (Shepperd's method)."""
    m = rotation
    trace = np.trace(m)
    candidates = [trace, m[0, 0], m[1, 1], m[2, 2]]
    k = int(np.argmax(candidates))
    if k == 0:
        s = math.sqrt(1.0 + trace) * 2.0
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif k == 1:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2.0
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif k == 2:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2.0
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2.0
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    return q / np.linalg.norm(q)


def rotation_matrix(q) -> np.ndarray:
    """Rotation matrix (3,3) of a unit quaternion (w, x, y, z), through the rigid kernel."""
    out = np.empty((3, 3))
    quaternion_to_matrix(np.asarray(q, dtype=float), out)
    return out


def cross_matrix(v) -> np.ndarray:
    """The matrix (3,3) of the cross product with ``v``: ``cross_matrix(v) @ r == np.cross(v, r)``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def quaternion_multiply(a, b) -> np.ndarray:
    """Hamilton product a * b of quaternions (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])
