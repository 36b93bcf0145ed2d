#!/usr/bin/env python
"""Describe the asteroid of a scene: shape checks, mass, spin, gravity and surface at the site.

    python scripts/describe_asteroid.py                        # the built-in default scene (synthetic body)
    python scripts/describe_asteroid.py --config paper_silicone --json   # the paper scenes' body: bennu-radar
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from flexland_env.asteroid.body import Asteroid
from flexland_env.asteroid.gravity import PolyhedronGravity
from flexland_env.config import load_scene


def describe(config_path: str | None) -> dict:
    """Numbers describing the scene's asteroid (SI units)."""
    started = time.perf_counter()
    scene = load_scene(config_path)
    body = Asteroid.from_config(scene.asteroid)
    exact = PolyhedronGravity.from_gm(body.shape, body.gm)
    potential, acceleration, tensor = exact.evaluate(body.site)
    query = body.surface.query(body.site)
    rung = body.gravity.acceleration(body.site)
    return {
        "scene": scene.name,
        "shape": body.shape.summary(),
        "gm_m3_s2": body.gm,
        "mass_kg": exact.mass,
        "density_kg_m3": exact.density,
        "rotation_period_s": scene.asteroid.rotation_period,
        "spin_rate_rad_s": body.spin_rate,
        "gravity_model": type(body.gravity).__name__,
        "surface_model": type(body.surface).__name__,
        "site_m": body.site.tolist(),
        "site_polyhedron_potential_J_kg": float(potential),
        "site_polyhedron_acceleration_m_s2": acceleration.tolist(),
        "site_gravity_magnitude_m_s2": float(np.linalg.norm(acceleration)),
        "site_rung_acceleration_error_rel": float(np.linalg.norm(rung - acceleration) / np.linalg.norm(acceleration)),
        "site_gradient_trace_1_s2": float(np.trace(tensor)),
        "site_centrifugal_acceleration_m_s2": float(body.spin_rate**2 * math.hypot(*body.site[:2])),
        "site_surface_normal": query.normal[0].tolist(),
        "site_surface_curvature_radius_m": float(query.curvature_radius[0]),
        "seconds": time.perf_counter() - started,
    }


def print_table(info: dict) -> None:
    shape = info["shape"]
    rows = [
        ("shape", shape["label"]),
        ("mesh", f"{shape['vertices']} vertices, {shape['faces']} faces, {shape['edges']} edges, "
                 f"star-shaped: {shape['star_shaped']} ({shape['non_star_directions']} of "
                 f"{shape['star_directions_tested']} rays fail)"),
        ("volume", f"{shape['volume_m3']:.6g} m^3"),
        ("extents", " x ".join(f"{e:.1f}" for e in shape["extents_m"]) + " m"),
        ("radius", f"mean vertex {shape['mean_vertex_radius_m']:.2f} m, volume-equivalent "
                   f"{shape['volume_equivalent_radius_m']:.2f} m"),
        ("GM / mass / density", f"{info['gm_m3_s2']:.4f} m^3/s^2 / {info['mass_kg']:.4g} kg / "
                                f"{info['density_kg_m3']:.1f} kg/m^3"),
        ("spin", f"period {info['rotation_period_s'] / 3600:.6f} h, {info['spin_rate_rad_s']:.4e} rad/s about +z"),
        ("models", f"gravity {info['gravity_model']}, surface {info['surface_model']}"),
        ("landing site", "(" + ", ".join(f"{c:.2f}" for c in info["site_m"]) + ") m"),
        ("gravity at site", f"{info['site_gravity_magnitude_m_s2']:.4e} m/s^2 (polyhedron), rung error "
                            f"{info['site_rung_acceleration_error_rel']:.1e}; centrifugal "
                            f"{info['site_centrifugal_acceleration_m_s2']:.1e} m/s^2"),
        ("surface at site", "normal (" + ", ".join(f"{c:.4f}" for c in info["site_surface_normal"]) +
                            f"), curvature radius {info['site_surface_curvature_radius_m']:.1f} m"),
    ]
    width = max(len(name) for name, _ in rows)
    for name, value in rows:
        print(f"{name:<{width}}  {value}")
    for warning in shape["warnings"]:
        print(f"warning: {warning}")
    print(f"({info['seconds']:.1f} s)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", help="scene YAML (default: the built-in default scene)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    args = parser.parse_args(argv)
    info = describe(args.config)
    if args.json:
        print(json.dumps(info, indent=2))
    else:
        print_table(info)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
