"""Shape models in the asteroid body frame.

The body frame (docs/DESIGN.md section 2): origin at the centre of mass of the uniform-density
polyhedron, x along the axis of minimum inertia, z along the axis of maximum inertia (the
spin axis), right-handed; axis signs as in :func:`mass_properties.principal_frame`.
Coordinates are metres. ``load_shape`` reads a file or a built-in body (``bennu-radar``, the packaged
radar model; ``synthetic-bennu-top``, the synthetic default), checks it and moves it into that frame;
``file_to_body`` records the move.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..constants import BENNU_RADAR_SHA256, BUILTIN_SHAPES, DEFAULT_BUILTIN_SHAPE
from .builtin import BUILTIN_BODIES, builtin_label
from .mass_properties import centre_of_mass, inertia_tensor, principal_frame, signed_volume
from .mesh_checks import MeshError, MeshReport, check_star_shaped, heal_mesh, unique_edges, verify_mesh
from .shape_io import read_shape_file

#: accepted values of ``check``: raise on problems, repair what can be repaired, or skip.
CHECK_MODES = ("verify", "heal", "disable")


@dataclass(frozen=True, eq=False)
class ShapeModel:
    """A closed triangle mesh in the body frame.

    Attributes: ``vertices`` (n,3) float64 [m]; ``faces`` (m,3) int64, 0-based, counter-
    clockwise seen from outside; ``name`` (the built-in body's name, else the file's stem); ``source``
    (file path, or ``"builtin"``); ``synthetic`` (True for the synthetic body); ``sha256`` of the file
    (None for the synthetic body);
    ``file_to_body`` as ``(rotation (3,3), origin (3,))`` with
    ``body = rotation @ (file_metres - origin)``; ``report`` of the load-time checks.
    """

    vertices: np.ndarray
    faces: np.ndarray
    name: str
    source: str
    synthetic: bool
    sha256: str | None
    file_to_body: tuple[np.ndarray, np.ndarray]
    report: MeshReport = field(repr=False)

    def __post_init__(self) -> None:
        self.vertices.setflags(write=False)
        self.faces.setflags(write=False)

    @cached_property
    def volume(self) -> float:
        """Enclosed volume [m^3]."""
        return signed_volume(self.vertices, self.faces)

    @cached_property
    def edges(self) -> np.ndarray:
        """Unique undirected edges (k,2), vertex index pairs sorted."""
        return unique_edges(self.faces)[0]

    @cached_property
    def face_areas(self) -> np.ndarray:
        """Facet areas [m^2], shape (m,)."""
        a, b, c = (self.vertices[self.faces[:, j]] for j in range(3))
        return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)

    @property
    def surface_area(self) -> float:
        """Total surface area [m^2]."""
        return float(self.face_areas.sum())

    @cached_property
    def principal_moments(self) -> np.ndarray:
        """Principal moments of inertia per unit density [m^5], ascending (x, y, z)."""
        return np.diag(inertia_tensor(self.vertices, self.faces)).copy()

    @property
    def extents(self) -> np.ndarray:
        """Bounding-box size along x, y, z [m]."""
        return self.vertices.max(axis=0) - self.vertices.min(axis=0)

    @property
    def label(self) -> str:
        """The body in words: a built-in body's name and what it is, or a file's name and path."""
        if self.source == "builtin":
            return builtin_label(self.name)
        return f"{self.name} (shape file {self.source})"

    @property
    def is_bennu_radar_model(self) -> bool:
        """True when the file is byte-identical to the OSIRIS-REx ``Bennu-Radar.obj``."""
        return self.sha256 == BENNU_RADAR_SHA256

    def summary(self) -> dict:
        """Plain numbers describing the model (for printing or JSON)."""
        radii = np.linalg.norm(self.vertices, axis=1)
        return {
            "name": self.name,
            "source": self.source,
            "label": self.label,
            "synthetic": self.synthetic,
            "sha256": self.sha256,
            "vertices": len(self.vertices),
            "faces": len(self.faces),
            "edges": len(self.edges),
            "volume_m3": self.volume,
            "surface_area_m2": self.surface_area,
            "extents_m": self.extents.tolist(),
            "mean_vertex_radius_m": float(radii.mean()),
            "min_vertex_radius_m": float(radii.min()),
            "max_vertex_radius_m": float(radii.max()),
            "volume_equivalent_radius_m": float((3.0 * self.volume / (4.0 * np.pi)) ** (1.0 / 3.0)),
            "principal_moments_per_density_m5": self.principal_moments.tolist(),
            "star_shaped": self.report.star_shaped,
            "non_star_directions": int(len(self.report.non_star_directions)),
            "star_directions_tested": self.report.star_directions_tested,
            "warnings": list(self.report.warnings),
            "healed": list(self.report.healed),
        }


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def to_body_frame(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Move a mesh to its body frame; returns ``(body_vertices, rotation, origin)``."""
    origin = centre_of_mass(vertices, faces)
    centred = vertices - origin
    _, rotation = principal_frame(inertia_tensor(centred, faces))
    return centred @ rotation.T, rotation, origin


def load_shape(
    path: str | Path | None = None,
    units: str = "km",
    *,
    check: str = "verify",
    star_directions: int = 4096,
) -> ShapeModel:
    """Load a shape model (a file or a built-in body) in metres in the body frame.

    Args:
        path: ``.obj`` (1-based Wavefront) or ``.tab`` (PDS plate table, 0-based) file, or the name of
            a built-in body (``flexland_env.constants.BUILTIN_SHAPES``; ``units`` is then ignored):
            ``"bennu-radar"``, the packaged Bennu radar model (Nolan et al. 2013, its sha256 checked:
            :func:`flexland_env.asteroid.builtin.bennu_radar`), or ``"synthetic-bennu-top"``, the
            synthetic Bennu-like body; ``None`` gives ``DEFAULT_BUILTIN_SHAPE`` (the synthetic body).
        units: unit of the file's coordinates, ``"km"`` or ``"m"``.
        check: ``"verify"`` raises :class:`MeshError` naming every problem (non-manifold
            edges or vertices, inconsistent or inward winding, degenerate or duplicate
            facets); ``"heal"`` first repairs winding, duplicates and unused vertices and
            records what it did in ``report.healed``, then verifies; ``"disable"`` skips
            all checks (for meshes known good; the star-shape test is skipped too).
        star_directions: rays from the centre of mass used to test star shape (0 skips);
            failing directions are listed in ``report.non_star_directions``, not raised.
    """
    if check not in CHECK_MODES:
        raise ValueError(f"check={check!r} is not a check mode; allowed: {CHECK_MODES}")
    if star_directions < 0:
        raise ValueError(f"star_directions={star_directions} must be >= 0")
    if path is None:
        path = DEFAULT_BUILTIN_SHAPE
    if isinstance(path, str) and path in BUILTIN_SHAPES:
        builtin = BUILTIN_BODIES[path]
        vertices, faces = builtin.mesh()
        name, source, synthetic = path, "builtin", builtin.synthetic
        digest = None if builtin.file is None else _sha256(builtin.file)
    else:
        file = Path(path)
        if not file.suffix and not file.is_file():
            raise FileNotFoundError(f"{str(path)!r} is neither a shape-model file nor a built-in body "
                                    f"(built-in bodies: {', '.join(BUILTIN_SHAPES)})")
        vertices, faces = read_shape_file(file, units)
        name, source, synthetic, digest = file.stem, str(file), False, _sha256(file)

    healed: list[str] = []
    if check == "heal":
        vertices, faces, healed = heal_mesh(vertices, faces)
    if check == "disable":
        report = MeshReport(n_vertices=len(vertices), n_faces=len(faces), n_edges=0)
        report.warnings.append("mesh checks disabled by the caller")
    else:
        report = verify_mesh(vertices, faces)
        report.healed = healed
        if report.errors:
            problems = "\n  - ".join(report.errors)
            raise MeshError(f"shape model {source!r} fails its checks:\n  - {problems}")

    body_vertices, rotation, origin = to_body_frame(vertices, faces)
    if check != "disable" and star_directions:
        check_star_shaped(body_vertices, faces, star_directions, report)
    return ShapeModel(
        vertices=np.ascontiguousarray(body_vertices),
        faces=np.ascontiguousarray(faces, dtype=np.int64),
        name=name,
        source=source,
        synthetic=synthetic,
        sha256=digest,
        file_to_body=(rotation, origin),
        report=report,
    )
