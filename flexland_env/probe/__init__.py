"""The flexible probe: materials, chassis mesh and mass blocks, discrete-shell model."""

from .chassis import Chassis, MeshQuality, chassis_mesh, disk_mesh, make_chassis, mesh_quality
from .materials import PRESETS, Material, material
from .shell import DiscreteShell
from .structure import BeamCheck, ShellStructure, StaticResult, beam_check, elastica_tip_deflection, strip_mesh

__all__ = [
    "PRESETS",
    "BeamCheck",
    "Chassis",
    "DiscreteShell",
    "Material",
    "MeshQuality",
    "ShellStructure",
    "StaticResult",
    "beam_check",
    "chassis_mesh",
    "disk_mesh",
    "elastica_tip_deflection",
    "make_chassis",
    "material",
    "mesh_quality",
    "strip_mesh",
]
