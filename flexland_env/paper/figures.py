"""The paper's Figs. 11-16 drawn from the rows that :mod:`flexland_env.paper.reproduce` writes as CSV (SI units)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..plotting import plot_height_and_displacement, pyplot
from flexland_env.probe.chassis import make_chassis
from flexland_env.recording.geometry import fit_rotation


def plot_fig12(rows: list[dict], body: str, path: Path) -> None:
    """Rebound kinetic energy [J] against the chassis Young's modulus [Pa], escape energy across.

    ``rows`` of both models (column ``physics``): the default model by chassis model and integrator, the
    paper's literal model as one series, and each model's cross-checks.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 6.0))
    # (physics, chassis model or None: any, integrator kind or None: any, role, legend, marker, line, colour)
    kinds = (("default", "flexible", "explicit", "sweep", "flexible shell, explicit step", "o", "-", "tab:blue"),
             ("default", "flexible", "implicit", "sweep", "flexible shell, implicit scheme", "^", "-", "tab:green"),
             ("default", "rigid", None, "sweep", "rigid rung (stiff limit)", "s", ":", "tab:orange"),
             ("default", "flexible", "implicit", "check", "implicit cross-check", "D", "none", "tab:red"),
             ("literal", None, None, "sweep", "paper's model (hinge, per point)", "v", "--", "k"),
             ("literal", None, None, "check", "paper's model, kick-drift check", "P", "none", "tab:purple"))
    for physics, model, scheme, role, how, marker, line, colour in kinds:
        chosen = [r for r in rows if r["physics"] == physics and r["role"] == role
                  and (model is None or r["model"] == model)
                  and (scheme is None or (r["integrator"] == "implicit") == (scheme == "implicit"))]
        for key, fill, what in (("rebound_kinetic_energy_j", "full", "total kinetic energy (the paper's)"),
                                ("centre_of_mass_rebound_energy_j", "none", "of it the centre of mass's")):
            pts = [(r["young_modulus_pa"], r[key]) for r in chosen if r[key] is not None]
            if pts:
                e, k = zip(*pts)
                ax.plot(e, k, marker=marker, fillstyle=fill, ls=line, color=colour, label=f"{how}: {what}")
    escape = [r["escape_energy_j"] for r in rows if r["escape_energy_j"] is not None]
    if escape:
        ax.axhline(float(np.median(escape)), color="r", ls="--", label=f"escape energy {np.median(escape):.2f} J")
    ax.set_xscale("log")
    ax.set_xlabel("chassis Young's modulus [Pa]")
    ax.set_ylabel("kinetic energy after the first contact [J]")
    ax.set_yscale("log")  # the literal model's stiff chassis rebound ten times higher than the rubbers
    ax.set_title(f"Fig. 12: rebound energy against modulus\n{body}", fontsize=9)
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_fig13(rows: list[dict], labels: list[str], body: str, path: Path) -> None:
    """Displacement of the centre of mass (total, x, y, z) [m] and the dissipation [J] against time, per material."""
    plt = pyplot()
    keys = [("displacement_m", "(a) displacement [m]"), ("dx_m", "(b) x displacement [m]"),
            ("dy_m", "(c) y displacement [m]"), ("dz_m", "(d) z displacement [m]"),
            ("material_dissipation_j", "(e) material dissipation [J]"),
            ("collision_dissipation_j", "(f) collision dissipation [J]")]
    fig, axes = plt.subplots(3, 2, figsize=(10, 10), sharex=True)
    for ax, (key, title) in zip(axes.ravel(), keys):
        for label in labels:
            t = [r["time_s"] for r in rows if r["material"] == label]
            y = [r[key] for r in rows if r["material"] == label]
            ax.plot(t, y, label=label)
        ax.set_ylabel(title)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Fig. 13: four chassis materials, from 0.1 m above the surface until the rebound is clear "
                 f"(displacement since then)\n{body}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_landing_figures(landed: dict, body: str, out: Path, prefix: str) -> None:
    """Figs. 14 (trajectory), 15 (the probe at the snapshot times) and 16 (height, displacement) of the landing;
    ``body`` heads the titles' second line (the model and the body)."""
    plt = pyplot()
    col, summary = landed["series"], landed["summary"]
    t = col["time_s"]
    com = np.column_stack([col["com_x_m"], col["com_y_m"], col["com_z_m"]])
    starts = [summary["first_contact_time"]] + list(summary["later_contact_times"]) \
        if summary["first_contact_time"] is not None else []

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*com.T, lw=1, label="centre of mass")
    ax.scatter(*com[0], color="k", label="release")
    if summary["first_contact_point"] is not None:
        ax.scatter(*summary["first_contact_point"], color="r", label="first contact")
    if summary["rest_point"] is not None:
        ax.scatter(*summary["rest_point"], color="g", label="rest")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize=8)
    ax.set_title(f"Fig. 14: silicone probe trajectory, {t[-1]:.0f} s\n{body}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / f"{prefix}fig14_trajectory.png", dpi=120)
    plt.close(fig)

    snap = landed["snapshots"]
    triangles = make_chassis(edge_length=summary["edge_length_m"]).triangles
    times = np.unique(snap["time_s"])
    fig = plt.figure(figsize=(12, 3.6))
    for k, when in enumerate(times):
        sel = snap["time_s"] == when
        x = np.column_stack([snap["x_m"][sel], snap["y_m"][sel], snap["z_m"][sel]])
        x = x - x.mean(axis=0)
        ax = fig.add_subplot(1, len(times), k + 1, projection="3d")
        ax.plot_trisurf(x[:, 0], x[:, 1], x[:, 2], triangles=triangles, color="tab:blue", alpha=0.8, lw=0.1)
        ax.set_xlim(-1.1, 1.1)
        ax.set_ylim(-1.1, 1.1)
        ax.set_zlim(-1.1, 1.1)
        height = np.interp(when, t, col["height_m"])
        ax.set_title(f"{when:g} s, centre {height:.2f} m above surface", fontsize=8)
    fig.suptitle(f"Fig. 15: the silicone probe (relative to its centroid)\n{body}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / f"{prefix}fig15_snapshots.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    plot_height_and_displacement(axes, t, col["height_m"], com)
    axes[1].set_xlabel("time [s]")
    for start in starts:
        for ax in axes:
            ax.axvline(start, color="0.7", lw=0.6, zorder=0)
    fig.suptitle(f"Fig. 16: silicone landing (grey: contact starts)\n{body}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / f"{prefix}fig16_distance_displacement.png", dpi=120)
    plt.close(fig)


def plot_fig11(dome: dict, body: str, path: Path) -> None:
    """The dome at its snapshot times (side view, its rigid motion taken out: centroid and the best-fitting
    rotation of the rest shape) and its deformation [m] and energies [J] against time."""
    plt = pyplot()
    col, snap, summary = dome["series"], dome["snapshots"], dome["summary"]
    chassis = make_chassis(edge_length=summary["edge_length_m"], dome_height=summary["dome_height_m"])
    rest = chassis.vertices - chassis.vertices.mean(axis=0)
    times = np.unique(snap["time_s"])
    fig = plt.figure(figsize=(12, 7.5))
    grid = fig.add_gridspec(2, len(times))
    for k, (when, name) in enumerate(zip(times, summary["snapshot_names"])):
        sel = snap["time_s"] == when
        now = np.column_stack([snap["x_m"][sel], snap["y_m"][sel], snap["z_m"][sel]])
        x = (now - now.mean(axis=0)) @ fit_rotation(rest, now)  # in the rest shape's best-fitting frame
        ax = fig.add_subplot(grid[0, k], projection="3d")
        ax.plot_trisurf(x[:, 0], x[:, 1], x[:, 2], triangles=chassis.triangles, color="tab:olive", alpha=0.85,
                        lw=0.1)
        ax.plot_trisurf(rest[:, 0], rest[:, 1], rest[:, 2], triangles=chassis.triangles, color=(0, 0, 0, 0),
                        edgecolor="0.5", lw=0.15)
        ax.view_init(elev=10, azim=-60)
        ax.set_xlim(-1.1, 1.1)
        ax.set_ylim(-1.1, 1.1)
        ax.set_zlim(-0.55, 0.55)
        ax.set_box_aspect((1.0, 1.0, 0.5))  # metres equal on the three axes
        ax.set_title(f"{when:.2f} s: {name}\n(grey: the rest shape)", fontsize=8)
    t = col["time_s"]
    ax = fig.add_subplot(grid[1, : len(times) // 2])
    ax.plot(t, col["deformation_max_m"], label="largest vertex distance from the rigidly moved rest shape")
    ax.plot(t, col["deformation_rms_m"], label="its RMS over the vertices")
    ax.plot(t, col["rise_m"], label="apex over the rim centroid")
    ax.axhline(summary["dome_height_m"], color="0.6", ls=":", label=f"rest rise {summary['dome_height_m']:g} m")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("[m]")
    ax.legend(fontsize=7)
    ax = fig.add_subplot(grid[1, len(times) // 2:])
    for key, label in (("kinetic_j", "kinetic"), ("elastic_j", "elastic (membrane + bending)"),
                       ("material_dissipation_j", "material dissipation"),
                       ("collision_dissipation_j", "collision dissipation")):
        ax.plot(t, col[key], label=label)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("energy [J]")
    ax.legend(fontsize=7)
    fig.suptitle(f"Fig. 11: the flexible dome (\"straw hat\", {summary['dome_height_m']:g} m high, "
                 f"{summary['material']}), from 0.1 m above the surface\n{body}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
