"""The object library: outlines in the object's own frame and their true local curvature.

Pure geometry (no physics engine): :mod:`tactile_cli.plant` builds the rigid bodies from
these outlines, and evaluation reads the true radius of curvature at the true contacts.
An object's own frame has its origin at the centroid; ``width`` is along its x axis, which
the blind grasp places across the two fingers (along W's x axis), ``height`` along its y.
"""

from __future__ import annotations

import difflib
import json
import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import ObjectError, ObjectFileError

BUILTIN = ("circle", "ellipse", "rounded-rectangle", "polygon")

#: default sizes (width, height) in m and masses in kg of the built-in objects
DEFAULTS = {
    "circle": ((0.030, 0.030), 0.030),
    "ellipse": ((0.030, 0.042), 0.030),
    "rounded-rectangle": ((0.040, 0.030), 0.030),
    "polygon": ((0.0, 0.0), 0.030),
}
DEFAULT_CORNER_RADIUS_M = 0.013
#: sizes the two fingers can hold between their distal pads (width and height)
MIN_SIZE_M, MAX_SIZE_M = 0.005, 0.060


@dataclass(frozen=True)
class ObjectSpec:
    """One object: its kind, size (m), mass (kg) and, for a polygon, its vertices (m)."""

    kind: str
    width_m: float
    height_m: float
    mass_kg: float
    corner_radius_m: float = 0.0
    vertices_m: tuple[tuple[float, float], ...] = ()
    source: str = ""

    @property
    def name(self) -> str:
        if self.kind == "polygon" and self.source:
            return Path(self.source).stem
        return self.kind

    # --- geometry --------------------------------------------------------------------
    def outline(self, n: int = 256) -> np.ndarray:
        """Closed outline, counter-clockwise, (N, 2), m, in the object's frame."""
        a, b = self.width_m / 2, self.height_m / 2
        if self.kind in ("circle", "ellipse"):
            t = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
            return np.stack([a * np.cos(t), b * np.sin(t)], axis=1)
        if self.kind == "rounded-rectangle":
            r = self.corner_radius_m
            per = max(4, n // 4)
            pts = []
            for cx, cy, start in ((a - r, b - r, 0.0), (-a + r, b - r, 0.5 * math.pi),
                                  (-a + r, -b + r, math.pi), (a - r, -b + r, 1.5 * math.pi)):
                t = start + np.linspace(0.0, 0.5 * math.pi, per)
                pts.append(np.stack([cx + r * np.cos(t), cy + r * np.sin(t)], axis=1))
            return np.concatenate(pts)
        return np.asarray(self.vertices_m, dtype=float)

    def local_radius_m(self, point_o) -> float:
        """True radius of curvature of the outline nearest ``point_o`` (inf on a flat part)."""
        x, y = float(point_o[0]), float(point_o[1])
        a, b = self.width_m / 2, self.height_m / 2
        if self.kind == "circle":
            return a
        if self.kind == "ellipse":
            t = math.atan2(y / b, x / a)
            return (a * a * math.sin(t) ** 2 + b * b * math.cos(t) ** 2) ** 1.5 / (a * b)
        if self.kind == "rounded-rectangle":
            r = self.corner_radius_m
            if abs(x) > a - r and abs(y) > b - r:
                return r
            return math.inf
        verts = self._vertices_xy
        d = np.hypot(verts[0] - x, verts[1] - y)  # the distance of each vertex to the point
        return 0.0 if np.minimum.reduce(d) < 0.5e-3 else math.inf

    @cached_property
    def _vertices_xy(self) -> np.ndarray:
        """The polygon's vertices as two rows, x and y (m), read-only (computed once)."""
        xy = np.ascontiguousarray(self.outline().T)
        xy.setflags(write=False)
        return xy


def _polygon_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _turns(v: np.ndarray) -> tuple[bool, bool]:
    """(turns one way only, turns exactly once around) of a closed outline, in O(n).

    Both: a simple convex polygon. Not once around: the outline crosses itself (a simple
    polygon, convex or not, turns exactly once).
    """
    edges = np.roll(v, -1, axis=0) - v
    nxt = np.roll(edges, -1, axis=0)
    cross = edges[:, 0] * nxt[:, 1] - edges[:, 1] * nxt[:, 0]
    scale = float(np.max(np.abs(edges))) ** 2
    one_way = bool(np.all(cross >= -1e-12 * scale) or np.all(cross <= 1e-12 * scale))
    turning = float(np.arctan2(cross, np.sum(edges * nxt, axis=1)).sum())
    return one_way, abs(abs(turning) - 2 * math.pi) < 1e-6


def _first_crossing(v: np.ndarray) -> tuple[int, int] | None:
    """The first pair (i, j), i < j, of non-adjacent edges that properly cross, or None.

    Each edge is tested against all later edges at once (numpy), so the search costs
    O(n^2) elementary tests but O(n) Python steps; it runs only for outlines that are not
    convex (those are refused anyway; this only names the crossing edges): always when the
    outline does not turn once around (it must cross itself), for up to 2000 points else.
    """
    n = len(v)
    a, b = v, np.roll(v, -1, axis=0)

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    for i in range(n - 2):
        j = np.arange(i + 2, n if i > 0 else n - 1)
        if not len(j):
            continue
        d1, d2 = orient(a[j], b[j], a[i]), orient(a[j], b[j], b[i])
        d3, d4 = orient(a[i], b[i], a[j]), orient(a[i], b[i], b[j])
        hit = np.flatnonzero((d1 * d2 < 0) & (d3 * d4 < 0))
        if len(hit):
            return i, int(j[hit[0]])
    return None


def validate_polygon(vertices_m: np.ndarray, source: str) -> np.ndarray:
    """Check an outline and return it centred on its centroid, counter-clockwise."""
    v = np.asarray(vertices_m, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2:
        raise ObjectError(f"{source}: expected a list of [x, y] points", field="object", path=source)
    if len(v) >= 2 and np.allclose(v[0], v[-1]):
        v = v[:-1]
    if len(v) < 3:
        raise ObjectError(f"{source}: an outline needs at least 3 points, got {len(v)}", field="object", path=source)
    if not np.all(np.isfinite(v)):
        raise ObjectError(f"{source}: outline has non-finite coordinates", field="object", path=source)
    one_way, once = _turns(v)
    if not once or not one_way and len(v) <= 2000:  # name the crossing edges (the search is O(n^2))
        crossing = _first_crossing(v)
        if crossing is not None:
            i, j = crossing
            raise ObjectError(f"{source}: outline is self-intersecting (edges {i} and {j} cross)",
                              field="object", path=source)
    area = _polygon_area(v)
    if abs(area) < 1e-8:
        raise ObjectError(f"{source}: outline has no area", field="object", path=source)
    if area < 0:
        v = v[::-1]
    edges = np.roll(v, -1, axis=0) - v
    cross = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    if np.any(cross < -1e-12):
        raise ObjectError(f"{source}: outline is not convex (the plant models convex rigid objects)",
                          field="object", path=source)
    # centroid of the polygon area
    x, y = v[:, 0], v[:, 1]
    c = x * np.roll(y, -1) - np.roll(x, -1) * y
    a = 0.5 * c.sum()
    cx = float(np.sum((x + np.roll(x, -1)) * c) / (6 * a))
    cy = float(np.sum((y + np.roll(y, -1)) * c) / (6 * a))
    return v - [cx, cy]


def _numbers(points) -> bool:
    """A list of [x, y] pairs of real numbers (JSON true/false are not coordinates)."""
    return isinstance(points, list) and all(
        isinstance(p, list) and len(p) == 2 and all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in p)
        for p in points)


def parse_size(text: str | None) -> tuple[float, float] | None:
    """``"40x25"`` or ``"30"`` (mm) -> (width_m, height_m)."""
    if text is None:
        return None
    parts = str(text).lower().replace("mm", "").split("x")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ObjectError(f"{text!r}: expected WIDTHxHEIGHT in mm, e.g. 40x25", field="size") from None
    if len(values) == 1:
        values = values * 2
    if len(values) != 2 or not all(math.isfinite(v) and MIN_SIZE_M * 1e3 <= v <= MAX_SIZE_M * 1e3 for v in values):
        raise ObjectError(f"{text!r}: width and height must be between {MIN_SIZE_M * 1e3:g} and "
                                  f"{MAX_SIZE_M * 1e3:g} mm", field="size")
    return values[0] * 1e-3, values[1] * 1e-3


def make_object(name: str, size: str | None = None, mass_g: float | None = None,
                corner_radius_mm: float | None = None) -> ObjectSpec:
    """An object by built-in name, or a polygon from a JSON file of points in mm.

    The JSON file holds ``{"points": [[x, y], ...]}`` or a bare list of points (mm).
    """
    if mass_g is not None and not (math.isfinite(mass_g) and 0 < mass_g <= 2000):
        raise ObjectError(f"{mass_g!r}: must be in (0, 2000] g", field="mass_g")
    path = Path(name)
    if name not in BUILTIN and (path.suffix.lower() == ".json" or path.exists()):
        if not path.is_file():
            raise ObjectError(f"{name}: object file does not exist", field="object", path=name)
        try:
            data = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ObjectFileError(f"{name}: not a JSON object file ({exc})", field="object", path=name) from None
        if size is not None:
            raise ObjectError(f"{size!r} does not apply to {name}: an outline has its own size", field="size")
        if corner_radius_mm is not None:
            raise ObjectError(f"{corner_radius_mm!r} does not apply to {name} (rounded "
                                                  "rectangles only)", field="corner_radius_mm")
        pts = data.get("points") if isinstance(data, dict) else data
        if not _numbers(pts):
            raise ObjectFileError(f"{name}: 'points' must be a list of [x, y] in mm", field="object", path=name)
        try:
            verts = np.asarray(pts, dtype=float) * 1e-3
        except (TypeError, ValueError, OverflowError):
            raise ObjectFileError(f"{name}: 'points' must be a list of [x, y] in mm", field="object",
                                  path=name) from None
        try:
            v = validate_polygon(verts, name)
        except ObjectError as exc:
            raise ObjectFileError(str(exc), field="object", path=name) from None
        w, h = float(np.ptp(v[:, 0])), float(np.ptp(v[:, 1]))
        if not (MIN_SIZE_M <= w <= MAX_SIZE_M and MIN_SIZE_M <= h <= MAX_SIZE_M):
            raise ObjectFileError(f"{name}: the outline is {w * 1e3:.1f} x {h * 1e3:.1f} mm; the hand holds "
                                            f"objects {MIN_SIZE_M * 1e3:g} to {MAX_SIZE_M * 1e3:g} mm wide and high",
                                  field="object", path=name)
        mass = (mass_g if mass_g is not None else DEFAULTS["polygon"][1] * 1e3) * 1e-3
        return ObjectSpec("polygon", w, h, mass, 0.0, tuple(map(tuple, v.tolist())), str(name))
    if name not in BUILTIN or name == "polygon":
        close = difflib.get_close_matches(str(name).lower(), [b for b in BUILTIN if b != "polygon"], n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]}?)" if close else ""
        raise ObjectError(f"unknown object {name!r}{hint}: choose circle, ellipse, rounded-rectangle or a JSON file "
                          "of points", field="object")
    if corner_radius_mm is not None and name != "rounded-rectangle":
        raise ObjectError(f"{corner_radius_mm!r} does not apply to a {name} (rounded "
                                              "rectangles only)", field="corner_radius_mm")
    (w, h), mass = DEFAULTS[name]
    parsed = parse_size(size)
    if parsed is not None:
        w, h = parsed
    if name == "circle":
        if parsed is not None and abs(w - h) > 1e-12 and size is not None and "x" in str(size).lower():
            raise ObjectError(f"{size!r}: a circle has one diameter", field="size")
        h = w
    r = 0.0
    if name == "rounded-rectangle":
        r = (corner_radius_mm * 1e-3) if corner_radius_mm is not None else min(DEFAULT_CORNER_RADIUS_M, 0.4 * min(w, h))
        if not 0 < r < 0.5 * min(w, h):
            raise ObjectError("corner radius must be > 0 and below half the smaller side", field="corner_radius_mm")
    if mass_g is not None:
        mass = mass_g * 1e-3
    return ObjectSpec(name, w, h, mass, r)
