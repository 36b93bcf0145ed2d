"""The ``rgb_array`` picture of FlexProbeLanding: a side view in the landing site's frame, drawn with NumPy.

Horizontal axis: tangent1 of the site; vertical axis: the site normal (both [m], the same scale).
The view follows the probe: centred on it horizontally, its lower edge :data:`GROUND_MARGIN` below
the ground under the probe, at least :data:`MIN_VIEW_HEIGHT` tall and taller when the probe hops
higher, so that the probe and the ground near it are always in the picture. Drawn: the sky, the
surface along the tangent1 line through the probe (filled below), the chassis mesh's edges
(projected, so a flat chassis seen edge-on is a band and a tilted one an ellipse), the probe's
contact points within :data:`CONTACT_GAP` of the ground (touching; the gap is measured from the
point's contact surface, ``probe.contact_offset`` below it), the three mass blocks, their jet
forces as arrows (:data:`ARROW_PER_NEWTON`, pointing the way the jet pushes the block), the site
(a green mark on the ground) and a 1 m scale bar. No plotting library is needed.
"""

from __future__ import annotations

import numpy as np

#: picture size [pixel].
WIDTH, HEIGHT = 600, 400
#: arrow length [m] per newton of jet force.
ARROW_PER_NEWTON = 0.5
#: the view's least height [m] (its width is WIDTH / HEIGHT times that: the 2 m chassis spans most of it).
MIN_VIEW_HEIGHT = 1.8
#: the ground [m] shown below its height under the probe, and the sky [m] above the probe's top.
GROUND_MARGIN, SKY_MARGIN = 0.5, 0.3
#: a contact point of the probe whose contact surface is closer to the ground than this [m] is drawn as touching.
CONTACT_GAP = 0.005
#: samples of the surface profile across the view (interpolated between for each pixel column).
PROFILE_SAMPLES = 97

COLOURS = {"sky_top": (12, 16, 38), "sky_bottom": (52, 62, 96), "ground": (150, 126, 98), "ground_edge": (96, 76, 58),
           "chassis": (217, 83, 79), "contact": (255, 220, 60), "block": (200, 200, 210), "jet": (80, 170, 255),
           "site": (44, 200, 70), "scale": (230, 230, 230)}

_BACKGROUND: dict = {}  # the sky gradient, the ground colour and the row numbers, made once
_EDGES: dict = {}  # the chassis edges of a triangle array, made once per mesh


def _background() -> dict:
    if not _BACKGROUND:
        fraction = np.linspace(0.0, 1.0, HEIGHT)[:, None]
        top, bottom = np.array(COLOURS["sky_top"], float), np.array(COLOURS["sky_bottom"], float)
        column = ((1.0 - fraction) * top + fraction * bottom).astype(np.uint8)
        _BACKGROUND["sky"] = np.repeat(column[:, None, :], WIDTH, axis=1)
        _BACKGROUND["ground"] = np.full((HEIGHT, WIDTH, 3), COLOURS["ground"], dtype=np.uint8)
        _BACKGROUND["rows"] = np.arange(HEIGHT)[:, None]
    return _BACKGROUND


def _edges(triangles: np.ndarray) -> np.ndarray:
    """The unique edges (E, 2) of a triangle array (cached by the array's identity and shape)."""
    key = (id(triangles), triangles.shape)
    if key not in _EDGES:
        pairs = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
        _EDGES[key] = np.unique(np.sort(pairs, axis=1), axis=0)
    return _EDGES[key]


class _Canvas:
    """A picture and the map from site-frame (x, z) [m] to its pixels."""

    def __init__(self, left: float, top: float, metres_per_pixel: float, surface_row: np.ndarray):
        background = _background()
        self.image = background["sky"].copy()
        np.copyto(self.image, background["ground"], where=(background["rows"] >= surface_row[None, :])[:, :, None])
        self.left, self.top, self.scale = left, top, metres_per_pixel

    def pixels(self, x, z) -> tuple[np.ndarray, np.ndarray]:
        return (np.asarray(x) - self.left) / self.scale, (self.top - np.asarray(z)) / self.scale

    def dots(self, x, z, colour, radius: int = 0) -> None:
        """Squares of side 2 radius + 1 pixels at the points (x, z) [m], clipped to the picture."""
        column, row = self.pixels(x, z)
        column, row = np.rint(np.atleast_1d(column)).astype(int), np.rint(np.atleast_1d(row)).astype(int)
        if len(column) <= 8:  # a few big squares: one slice each
            for c, r in zip(column, row):
                rows, columns = slice(max(r - radius, 0), max(r + radius + 1, 0)), slice(max(c - radius, 0),
                                                                                         max(c + radius + 1, 0))
                self.image[rows, columns] = colour
            return
        offsets = np.arange(-radius, radius + 1)
        c = (column[:, None, None] + offsets[None, None, :]).repeat(len(offsets), axis=1).ravel()
        r = (row[:, None, None] + offsets[None, :, None]).repeat(len(offsets), axis=2).ravel()
        inside = (c >= 0) & (c < WIDTH) & (r >= 0) & (r < HEIGHT)
        self.image[r[inside], c[inside]] = colour

    def segments(self, start: np.ndarray, end: np.ndarray, colour, radius: int = 0) -> None:
        """Straight lines from each ``start`` (n, 2) to its ``end`` (n, 2) [m, (x, z)], a dot a pixel."""
        if len(start) == 0:
            return
        samples = np.ceil(np.max(np.abs(end - start), axis=1) / self.scale).astype(int) + 1
        which = np.repeat(np.arange(len(start)), samples)
        first = np.cumsum(samples) - samples
        t = (np.arange(len(which)) - first[which]) / np.maximum(samples[which] - 1, 1)
        points = start[which] + t[:, None] * (end - start)[which]
        self.dots(points[:, 0], points[:, 1], colour, radius)


def draw_side_view(sim, site: np.ndarray, frame: np.ndarray, jets_local: np.ndarray) -> np.ndarray:
    """The picture (HEIGHT, WIDTH, 3) uint8 of ``sim``'s probe over its site; ``frame`` rows are the site's
    tangent1, tangent2 and normal [body frame], ``jets_local`` (B, 3) the jet forces [N] in that frame."""
    state = sim.state
    points = (state.origin + state.position - site) @ frame.T  # site frame [m]
    blocks = (state.origin + state.block_centre - site) @ frame.T
    centre = float(points[:, 0].mean())
    level = float(points[:, 2].mean())
    below = sim.asteroid.surface.query(site + centre * frame[0] + level * frame[2]).foot[0]
    ground = float((below - site) @ frame[2])
    bottom = min(ground, float(points[:, 2].min())) - GROUND_MARGIN
    height = max(MIN_VIEW_HEIGHT, float(points[:, 2].max()) + SKY_MARGIN - bottom)
    width = height * WIDTH / HEIGHT
    left, top, scale = centre - width / 2, bottom + height, height / HEIGHT

    # the ground: the surface along tangent1 through the probe, filled below
    s = np.linspace(left, left + width, PROFILE_SAMPLES)
    line = site + s[:, None] * frame[0] + level * frame[2]
    profile = (sim.asteroid.surface.query(line).foot - site) @ frame.T
    columns_x = left + (np.arange(WIDTH) + 0.5) * scale
    surface_z = np.interp(columns_x, profile[:, 0], profile[:, 2])
    surface_row = np.clip(np.rint((top - surface_z) / scale), 0, HEIGHT).astype(int)
    canvas = _Canvas(left, top, scale, surface_row)
    canvas.dots(columns_x, surface_z, COLOURS["ground_edge"], radius=1)

    # the chassis, the points touching the ground, the blocks and their jets
    xz = points[:, [0, 2]]
    edges = _edges(sim.probe.shell.triangles)
    canvas.segments(xz[edges[:, 0]], xz[edges[:, 1]], COLOURS["chassis"])
    offset = sim.probe.contact_offset
    gap = points[:, 2] - offset - np.interp(points[:, 0], columns_x, surface_z)
    touching = (offset >= 0.0) & (gap < CONTACT_GAP)
    canvas.dots(points[touching, 0], points[touching, 2], COLOURS["contact"], radius=1)
    canvas.dots(blocks[:, 0], blocks[:, 2], COLOURS["block"], radius=5)
    pushing = np.any(jets_local != 0.0, axis=1)
    if pushing.any():
        start = blocks[pushing][:, [0, 2]]
        tip = start + ARROW_PER_NEWTON * jets_local[pushing][:, [0, 2]]
        canvas.segments(start, tip, COLOURS["jet"], radius=1)
        back = (start - tip) * 0.25
        for turn in (np.array([[0.9, -0.45], [0.45, 0.9]]), np.array([[0.9, 0.45], [-0.45, 0.9]])):
            canvas.segments(tip, tip + back @ turn.T, COLOURS["jet"], radius=1)

    # the site and a 1 m scale bar
    canvas.dots([0.0], [float(np.interp(0.0, columns_x, surface_z))], COLOURS["site"], radius=3)
    bar_x = canvas.left + 20 * canvas.scale
    bar_z = canvas.top - (HEIGHT - 12) * canvas.scale
    canvas.segments(np.array([[bar_x, bar_z]]), np.array([[bar_x + 1.0, bar_z]]), COLOURS["scale"], radius=1)
    return canvas.image
