"""Structural checks of the discrete shell (paper Fig. 9-10) at several mesh resolutions.

Runs the clamped steel cantilever strip (tip load) and the simply supported silicone
strip (central load) against beam theory with the plate stiffness D b, prints the error
table, and writes docs/figures/shell_beam_checks.csv and .png.  With --large-deflection it
adds a geometrically nonlinear cantilever against the elastica; with --chassis it measures
the uniform-bending energy of the chassis mesh against the continuum.

With --plates it solves Kirchhoff plates (circle on the ring mesh, square on each diagonal pattern; simply
supported, clamped and clamped by a pinned ghost ring; uniform and central point load) for each bending model
(hinge, Koiter average normal, Koiter director angle) at several refinements, and the dome's point-load
stiffness against Reissner's; prints a table, writes docs/figures/shell_plate_checks.csv, .json and .png
(the convergence figure).

    python scripts/shell_checks.py
    python scripts/shell_checks.py --plates --no-strips
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from flexland_env.probe import DiscreteShell, Material, beam_check, disk_mesh, material
from flexland_env.probe.plates import PLATE_LOADS, dome_check, plate_check
from flexland_env.probe.structure import DIAGONALS, elastica_tip_deflection

MODELS = {"hinge": ("hinge", "director"), "average": ("koiter", "average"), "director": ("koiter", "director")}
PLATE_GOALS = {"uniform": 0.02, "point": 0.05}  # relative error at edges of a twentieth of the span or finer

CASES = (
    ("cantilever", "steel", 0.01, "Fig. 9: clamped steel strip, tip load"),
    ("simply_supported", "silicone_rubber", 0.02, "Fig. 10: simply supported silicone strip, central load"),
)


def _parse_meshes(text: str) -> list[tuple[int, int]]:
    try:
        meshes = [tuple(int(v) for v in item.split("x")) for item in text.split(",")]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--meshes {text!r}: expected e.g. 10x2,20x4") from exc
    if any(len(m) != 2 for m in meshes):
        raise argparse.ArgumentTypeError(f"--meshes {text!r}: expected e.g. 10x2,20x4")
    return meshes


def chassis_bending(edge_length: float, kappa: float = 0.5):
    """Bending energy of the chassis mesh bent onto a cylinder (several axis directions)
    and a sphere, relative to the continuum (D/2)[(1-nu) tr(b^2) + nu tr(b)^2] A."""
    mat = material("silicone_rubber")
    v, t = disk_mesh(1.0, edge_length)
    shell = DiscreteShell(v, t, mat, 0.02, curvature="angle")
    d, area, nu = mat.bending_stiffness(0.02), shell.rest_areas.sum(), mat.poisson_ratio
    rows = []
    for deg in (0, 30, 60, 90):
        a = np.radians(deg)
        u = v[:, 0] * np.cos(a) + v[:, 1] * np.sin(a)
        w = -v[:, 0] * np.sin(a) + v[:, 1] * np.cos(a)
        xb, zb = np.sin(kappa * u) / kappa, (1 - np.cos(kappa * u)) / kappa
        x = np.column_stack((xb * np.cos(a) - w * np.sin(a), xb * np.sin(a) + w * np.cos(a), zb))
        rows.append((f"cylinder, axis at {deg} deg", shell.bending_energy(x) / (0.5 * d * kappa**2 * area) - 1))
    r = np.hypot(v[:, 0], v[:, 1])
    scale = np.where(r > 0, np.sin(kappa * r) / (kappa * np.maximum(r, 1e-300)), 1.0)
    x = np.column_stack((v[:, 0] * scale, v[:, 1] * scale, (1 - np.cos(kappa * r)) / kappa))
    rows.append(("sphere", shell.bending_energy(x) / (0.5 * d * 2 * (1 + nu) * kappa**2 * area) - 1))
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--meshes", type=_parse_meshes, default=_parse_meshes("10x2,20x4,40x8,80x16"),
                        help="strip meshes, cells along x cells across, e.g. 10x2,20x4 (default 10x2,20x4,40x8,80x16)")
    parser.add_argument("--out", type=Path, default=Path("docs/figures/shell_beam_checks"),
                        help="output path without suffix (writes .csv and .png)")
    parser.add_argument("--diagonals", choices=DIAGONALS, default="rows",
                        help="diagonal pattern of the strip meshes (default rows: mirror-symmetric)")
    parser.add_argument("--large-deflection", action="store_true",
                        help="also solve the nu = 0 steel cantilever at P L^2 / (E I) = 1 against the elastica")
    parser.add_argument("--no-plot", action="store_true", help="skip the .png")
    parser.add_argument("--chassis", type=float, nargs="*", metavar="EDGE",
                        help="also measure uniform bending of the chassis mesh at these edge lengths [m]")
    parser.add_argument("--no-strips", action="store_true", help="skip the strip checks (and their files)")
    parser.add_argument("--plates", action="store_true",
                        help="also run the plate and dome checks (writes shell_plate_checks.csv/.json/.png)")
    parser.add_argument("--rings", type=_int_list, default=[5, 10, 20],
                        help="circle refinements: rings of the ring mesh, radius / edge (default 5,10,20)")
    parser.add_argument("--cells", type=_int_list, default=[10, 20, 40],
                        help="square refinements: cells per side, even (default 10,20,40)")
    parser.add_argument("--square-meshes", type=lambda t: t.split(","), default=["uniform", "checkerboard", "crossed"],
                        help=f"square diagonal patterns, of {DIAGONALS} (default uniform,checkerboard,crossed)")
    parser.add_argument("--models", type=lambda t: t.split(","), default=list(MODELS),
                        help="bending models: hinge,average,director (default all three)")
    parser.add_argument("--dome-edges", type=float, nargs="*", default=[0.06, 0.04, 0.03],
                        help="dome edge lengths [m] for the Reissner check (default 0.06 0.04 0.03)")
    parser.add_argument("--plate-out", type=Path, default=Path("docs/figures/shell_plate_checks"),
                        help="plate output path without suffix (writes .csv, .json and .png)")
    args = parser.parse_args(argv)
    bad = [m for m in args.models if m not in MODELS] + [m for m in args.square_meshes if m not in DIAGONALS]
    if bad:
        parser.error(f"unknown model or mesh {bad}; models {list(MODELS)}, meshes {list(DIAGONALS)}")
    if any(n % 2 for n in args.cells):
        parser.error(f"--cells {args.cells}: the square needs even cell counts (a vertex at the centre)")
    if not args.no_strips:
        _strip_checks(args)
    for edge in args.chassis or ():
        for label, err in chassis_bending(edge):
            print(f"chassis mesh edge {edge:g} m, {label:24s}: energy / continuum - 1 = {err:+.3f}")
    if args.plates:
        _plate_checks(args)
    return 0


def _int_list(text: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",")]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: expected integers, e.g. 10,20,40") from exc
    if any(v < 2 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: every refinement must be >= 2")
    return values


def _plate_cases(args):
    """(shape, mesh, refinements) x support x load x model, in the order of the table."""
    geometries = [("circle", "ring", args.rings)] + [("square", m, args.cells) for m in args.square_meshes]
    for shape, mesh, ns in geometries:
        for support in ("simple", "clamped", "ghost_ring"):
            for load in PLATE_LOADS:
                for model in args.models:
                    if support == "clamped" and model == "hinge":
                        continue  # the hinge model has no boundary rotation: its clamp is the ghost ring
                    yield shape, mesh, ns, support, load, model


def _plate_checks(args) -> None:
    import json

    from tqdm import tqdm

    cases = list(_plate_cases(args))
    rows = []
    with tqdm(total=sum(len(c[2]) for c in cases) + len(args.dome_edges) * len(args.models), desc="plates",
              unit="solve") as bar:
        for shape, mesh, ns, support, load, model in cases:
            bending, midedge = MODELS[model]
            for n in ns:
                c = plate_check(shape, support, load, mesh, n, bending, midedge)
                rows.append({"case": "plate", "shape": shape, "mesh": mesh, "support": support, "load": load,
                             "model": model, "n": n, "edge_over_span": c.edge_length / (2.0 if shape == "circle" else 1.0),
                             "w_m": c.w, "w_reference_m": c.w_reference, "error": c.error,
                             "vertices": c.vertices, "unknowns": c.unknowns, "wall_s": c.wall_s})
                bar.update()
        for model in args.models:
            bending, midedge = MODELS[model]
            for edge in args.dome_edges:
                d = dome_check(edge, bending, midedge)
                rows.append({"case": "dome", "shape": "dome", "mesh": "ring", "support": "simple", "load": "point",
                             "model": model, "n": 0, "edge_over_span": edge / 2.0, "w_m": d.stiffness,
                             "w_reference_m": d.reissner, "error": d.ratio - 1.0, "vertices": d.vertices,
                             "unknowns": 0, "wall_s": d.wall_s})
                bar.update()
    out = args.plate_out
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out.with_suffix(".csv"), "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    out.with_suffix(".json").write_text(json.dumps(rows, indent=1))
    print(f"wrote {out.with_suffix('.csv')} and {out.with_suffix('.json')}")
    _print_plate_table(rows)
    if not args.no_plot:
        _plot_plates(rows, out.with_suffix(".png"))
        print(f"wrote {out.with_suffix('.png')}")


def _print_plate_table(rows) -> None:
    """Markdown table: one line per (geometry, support, load, model), the errors at each refinement."""
    groups = {}
    for r in rows:
        groups.setdefault((r["shape"], r["mesh"], r["support"], r["load"], r["model"]), []).append(r)
    print("| plate | mesh | support | load | model | error at edge / span = ... | goal met |")
    print("|---|---|---|---|---|---|---|")
    for (shape, mesh, support, load, model), rs in groups.items():
        cells = ", ".join(f"{r['error']:+.2%} ({r['edge_over_span']:.3g})" for r in rs)
        if shape == "dome":
            goal = abs(rs[-1]["error"]) <= 0.03
        else:
            fine = [r for r in rs if r["edge_over_span"] <= 0.05 + 1e-12]
            errs = [abs(r["error"]) for r in rs]
            falling = all(b <= a for a, b in zip(errs, errs[1:]))
            goal = bool(fine) and all(abs(r["error"]) <= PLATE_GOALS[load] for r in fine) and falling
        print(f"| {shape} | {mesh} | {support} | {load} | {model} | {cells} | {'yes' if goal else 'no'} |")


def _plot_plates(rows, path: Path) -> None:
    """Convergence figure: one row per plate mesh (and the dome), one column per support and load; the colour
    is the bending model, dotted lines the pinned ghost ring in the clamped columns."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    geometries = list(dict.fromkeys((r["shape"], r["mesh"]) for r in rows if r["case"] == "plate"))
    columns = [("simple", "uniform"), ("simple", "point"), ("clamped", "uniform"), ("clamped", "point")]
    colours = {"hinge": "tab:red", "average": "tab:orange", "director": "tab:blue"}
    fig, axes = plt.subplots(len(geometries) + 1, len(columns), figsize=(3.6 * len(columns),
                                                                          2.9 * (len(geometries) + 1)), squeeze=False)
    for i, geometry in enumerate(geometries):
        for j, (support, load) in enumerate(columns):
            ax = axes[i, j]
            for model, colour in colours.items():
                for sup, style in ((support, "o-"), ("ghost_ring", "v:")) if support == "clamped" else ((support, "o-"),):
                    rs = [r for r in rows if (r["shape"], r["mesh"]) == geometry and r["support"] == sup
                          and r["load"] == load and r["model"] == model]
                    if rs:
                        ax.loglog([r["edge_over_span"] for r in rs], [max(abs(r["error"]), 1e-5) for r in rs], style,
                                  color=colour, ms=3, lw=1, label=f"{model}{' (ghost ring)' if sup == 'ghost_ring' else ''}")
            ax.axhline(PLATE_GOALS[load], color="grey", lw=0.6, ls="--")
            ax.axvline(0.05, color="grey", lw=0.6, ls=":")
            ax.set_title(f"{geometry[0]} ({geometry[1]}): {support}, {load}", fontsize=8)
            ax.grid(alpha=0.3, which="both")
            ax.tick_params(labelsize=7)
            if i == len(geometries) - 1:
                ax.set_xlabel("edge / span", fontsize=8)
            if j == 0:
                ax.set_ylabel("|relative error|", fontsize=8)
            if i == 0 and j in (0, 2):
                ax.legend(fontsize=6)
    dome = axes[-1, 0]
    for model, colour in colours.items():
        rs = [r for r in rows if r["case"] == "dome" and r["model"] == model]
        if rs:
            dome.loglog([r["edge_over_span"] for r in rs], [max(abs(r["error"]), 1e-5) for r in rs], "o-",
                        color=colour, ms=3, lw=1, label=model)
    dome.axhline(0.03, color="grey", lw=0.6, ls="--")
    dome.set_title("dome: apex stiffness vs Reissner", fontsize=8)
    dome.set_xlabel("edge / diameter", fontsize=8)
    dome.set_ylabel("|k / k_Reissner - 1|", fontsize=8)
    dome.grid(alpha=0.3, which="both")
    dome.legend(fontsize=6)
    for ax in axes[-1, 1:]:
        ax.axis("off")
    from matplotlib.ticker import NullFormatter

    for ax in axes.ravel():
        ax.xaxis.set_minor_formatter(NullFormatter())
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _strip_checks(args) -> None:
    results = []
    print(f"{'case':18s} {'mesh':>6s} {'w_shell [m]':>13s} {'w_beam [m]':>13s} {'error':>9s}")
    for kind, mat, h, _ in CASES:
        for n, ny in args.meshes:
            c = beam_check(kind, material(mat), n, ny, thickness=h, diagonals=args.diagonals)
            i = n if kind == "cantilever" else n // 2
            results.append((kind, mat, c))
            print(f"{kind:18s} {n:>3d}x{ny:<2d} {c.w_shell[i]:13.6e} {c.w_beam[i]:13.6e} {c.error:+9.2e}")

    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out.with_suffix(".csv"), "w", newline="") as fh:
        out = csv.writer(fh)
        out.writerow(["case", "material", "n_length", "n_width", "x_m", "w_shell_m", "w_beam_m"])
        for kind, mat, c in results:
            for x, ws, wb in zip(c.x, c.w_shell, c.w_beam):
                out.writerow([kind, mat, c.n_length, c.n_width, f"{x:.6g}", f"{ws:.9e}", f"{wb:.9e}"])
    print(f"wrote {args.out.with_suffix('.csv')}")

    if not args.no_plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        for ax, (kind, mat, h, title) in zip(axes, CASES):
            mine = [c for k, _, c in results if k == kind]
            finest = mine[-1]
            ax.plot(finest.x, -1e3 * finest.w_beam, "k-", lw=2, label="beam formula (D b)")
            for c in mine:
                ax.plot(c.x, -1e3 * c.w_shell, "o--", ms=3, label=f"DSM {c.n_length}x{c.n_width} (err {c.error:+.1e})")
            ax.set(title=title, xlabel="x [m]", ylabel="deflection [mm]")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.out.with_suffix(".png"), dpi=120)
        print(f"wrote {args.out.with_suffix('.png')}")

    if args.large_deflection:
        reference = elastica_tip_deflection(1.0)
        steel_nu0 = Material("steel_nu0", 201e9, 0.0, 7850.0)
        for n, ny in args.meshes:
            w = beam_check("cantilever", steel_nu0, n, ny, deflection_ratio=1 / 3, diagonals=args.diagonals).w_shell[-1]
            print(f"large deflection P L^2/(E I) = 1, {n}x{ny}: w_tip/L = {w:.6f}, "
                  f"elastica {reference:.6f}, error {w / reference - 1:+.2e}")


if __name__ == "__main__":
    raise SystemExit(main())
