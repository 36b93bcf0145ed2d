"""The built-in bodies: the Bennu radar model (packaged) and a SYNTHETIC Bennu-like "spinning top".

``bennu-radar`` is the radar shape model of (101955) Bennu (Nolan et al. 2013, "Shape model and surface
properties of the OSIRIS-REx target asteroid (101955) Bennu from radar and lightcurve observations",
Icarus 226, 629-640; NASA PDS data set EAR-A-I0037-5-BENNUSHAPE-V1.0), the OSIRIS-REx distribution
``Bennu-Radar.obj`` byte for byte: 1348 vertices, 2692 facets, kilometres. It ships with the package
(``flexland_env/asteroid/data/bennu_radar_nolan2013.obj``, provenance in
``flexland_env/asteroid/data/PROVENANCE.md``); its sha256 is checked every
time it is read.

``synthetic-bennu-top`` is not Bennu. It is a smooth star-shaped solid with Bennu's bulk numbers: extents
565 x 535 x 508 m (Bennu's radar model: 566.5 x 535.9 x 508.8 m), an equatorial ridge, the volume
GM / (G rho) = 6.159e7 m^3 that Bennu's GM (4.892 m^3/s^2) and bulk density (1190 kg/m^3) imply, and (in
the scenes) Bennu's spin.

Construction of the synthetic body (all deterministic): an icosphere (level 4: 2562 vertices, 5120 faces,
about 22 m edges at this size) is mapped radially onto the "top" (x/a)^2 + (y/b)^2 + |z/c|^p = 1 with the
target semi-axes, modulated by two small low-degree bumps that break the symmetry. With p near 1 the
meridian has nearly straight flanks meeting in an equatorial ridge (a spinning top) while the poles stay
smooth (the paper lands on the pole). The exponent p is solved so that the solid with the target extents
has the target volume (Bennu fills about 40% of its bounding box; an ellipsoid fills 52%).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np
from scipy.optimize import brentq

from ..constants import BENNU_RADAR_SHA256, BENNU_VOLUME
from .mass_properties import signed_volume
from .shape_io import ShapeFileError, read_shape_file

#: the packaged Bennu radar model (km), the OSIRIS-REx ``Bennu-Radar.obj``.
BENNU_RADAR_FILE = Path(__file__).resolve().parent / "data" / "bennu_radar_nolan2013.obj"

#: target full extents of the synthetic body along x, y, z [m].
SYNTHETIC_EXTENTS = (565.0, 535.0, 508.0)
#: icosphere subdivision level of the synthetic body.
SYNTHETIC_LEVEL = 4
#: amplitude of the symmetry-breaking bumps, as a fraction of the radius.
BUMP_AMPLITUDE = 0.02


def icosphere(level: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: ``(vertices (n,3), faces (m,3))``, outward counter-clockwise faces.

    Level k has 10 * 4^k + 2 vertices and 20 * 4^k faces.
    """
    t = (1.0 + 5.0**0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    vertices = [np.array(p, dtype=float) / np.linalg.norm(p) for p in v]
    faces = [tuple(tri) for tri in f]
    for _ in range(level):
        midpoint: dict[tuple[int, int], int] = {}

        def middle(i: int, j: int) -> int:
            key = (min(i, j), max(i, j))
            if key not in midpoint:
                p = vertices[i] + vertices[j]
                vertices.append(p / np.linalg.norm(p))
                midpoint[key] = len(vertices) - 1
            return midpoint[key]

        refined = []
        for a, b, c in faces:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            refined += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = refined
    return np.array(vertices), np.array(faces, dtype=np.int64)


def _radius(u: np.ndarray, semi_axes: np.ndarray, exponent: float) -> np.ndarray:
    """Radius [m] along unit directions ``u`` (n,3) of the top (x/a)^2 + (y/b)^2 + |z/c|^p = 1.

    Solved per direction by Newton's method on A r^2 + B r^p = 1 (monotone in r), then
    modulated by the small symmetry-breaking bumps.
    """
    scaled = u / semi_axes
    a_term = scaled[:, 0] ** 2 + scaled[:, 1] ** 2
    b_term = np.abs(scaled[:, 2]) ** exponent
    r = 1.0 / np.sqrt(a_term + b_term)  # start inside the ellipsoid bound
    for _ in range(60):
        f = a_term * r**2 + b_term * r**exponent - 1.0
        r = r - f / (2.0 * a_term * r + exponent * b_term * r ** (exponent - 1.0))
    x, y, z = u.T
    bumps = BUMP_AMPLITUDE * (x * y * z * 3.0 + 0.5 * (3 * z**2 - 1) * x)
    return r * (1.0 + bumps)


def _surface(directions: np.ndarray, exponent: float) -> np.ndarray:
    """Vertices with exactly the target extents for a meridian exponent ``exponent``."""
    semi_axes = np.asarray(SYNTHETIC_EXTENTS) / 2.0
    points = directions * _radius(directions, semi_axes, exponent)[:, None]
    low, high = points.min(axis=0), points.max(axis=0)
    # shift and stretch so the bounding box is exactly the target (keeps the shape's character)
    return (points - (low + high) / 2.0) * (np.asarray(SYNTHETIC_EXTENTS) / (high - low))


def synthetic_bennu() -> tuple[np.ndarray, np.ndarray]:
    """Vertices [m] and faces of the synthetic spinning top (before the principal-frame move)."""
    directions, faces = icosphere(SYNTHETIC_LEVEL)

    def volume_error(exponent: float) -> float:
        return signed_volume(_surface(directions, exponent), faces) - BENNU_VOLUME

    exponent = brentq(volume_error, 1.0, 2.0, xtol=1e-12)
    return _surface(directions, exponent), faces


def bennu_radar() -> tuple[np.ndarray, np.ndarray]:
    """Vertices [m] and faces of the packaged Bennu radar model (file frame), its sha256 checked first.

    Raises :class:`ShapeFileError` when the file is missing or is not the OSIRIS-REx ``Bennu-Radar.obj``.
    """
    if not BENNU_RADAR_FILE.is_file():
        raise ShapeFileError(f"the packaged Bennu radar model is missing: {BENNU_RADAR_FILE}; reinstall flexland-env")
    found = hashlib.sha256(BENNU_RADAR_FILE.read_bytes()).hexdigest()
    if found != BENNU_RADAR_SHA256:
        raise ShapeFileError(f"{BENNU_RADAR_FILE}: sha256 {found} is not the Bennu radar model's "
                             f"{BENNU_RADAR_SHA256}; the packaged file is damaged or replaced: reinstall flexland-env")
    return read_shape_file(BENNU_RADAR_FILE, units="km")


class BuiltinBody(NamedTuple):
    """A built-in body: how to make its mesh ([m], file frame), its packaged file (None: made here), whether it
    is synthetic, and what it is in words."""

    mesh: Callable[[], tuple[np.ndarray, np.ndarray]]
    file: Path | None
    synthetic: bool
    description: str


#: the built-in bodies by name (the names are ``flexland_env.constants.BUILTIN_SHAPES``).
BUILTIN_BODIES = {
    "bennu-radar": BuiltinBody(bennu_radar, BENNU_RADAR_FILE, False,
                               "the Bennu radar shape model, Nolan et al. 2013"),
    "synthetic-bennu-top": BuiltinBody(synthetic_bennu, None, True, "SYNTHETIC Bennu-like body, not Bennu"),
}


def builtin_label(name: str) -> str:
    """A built-in body in words: its name and what it is."""
    return f"{name} ({BUILTIN_BODIES[name].description})"
