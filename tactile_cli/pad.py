"""The distal DSA 9205 tactile pad: texel grid, mask, calibration, contact and sensor model.

Layout (sdh2.md): 6 cells across the finger (x) by 13 along it (y), pitch 3.4 mm, texel
index ``y * 6 + x``, row ``y = 0`` nearest the fingertip. Row ``y`` is centred at pad
coordinate ``s = pitch * (12 - y + 0.5)``. The 10 insensitive cells sit at the tapered tip:
row 0 keeps its 2 middle cells, rows 1-3 their 4 middle cells (68 sensitive cells).

What the controller sees, as on the real hand: the contact force is the sum of the texel
forces and the contact point is the force-weighted barycenter of the texel centres in s,
taken back onto the pad surface by the hand's FK. Frames of counts are ``(13, 6)`` arrays
indexed ``[y, x]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.special import ndtr

CELLS_X = 6
CELLS_Y = 13
MAX_COUNT = 4095


@dataclass(frozen=True)
class PadLayout:
    """Geometry and calibration of one distal pad (SI units)."""

    pitch_m: float = 0.0034
    force_per_count_n: float = 2.9 / MAX_COUNT

    def __post_init__(self) -> None:
        if not (math.isfinite(self.pitch_m) and self.pitch_m > 0):
            raise ValueError(f"texel pitch must be > 0, got {self.pitch_m!r}")
        if not (math.isfinite(self.force_per_count_n) and self.force_per_count_n > 0):
            raise ValueError(f"force per count must be > 0, got {self.force_per_count_n!r}")

    @cached_property
    def mask(self) -> np.ndarray:
        """Sensitive cells, bool (13, 6)."""
        mask = np.ones((CELLS_Y, CELLS_X), dtype=bool)
        mask[0, [0, 1, 4, 5]] = False
        mask[1:4, [0, 5]] = False
        return mask

    @cached_property
    def row_s_m(self) -> np.ndarray:
        """Pad coordinate s of each row's centre, (13,)."""
        return self.pitch_m * (CELLS_Y - 1 - np.arange(CELLS_Y) + 0.5)

    @property
    def length_m(self) -> float:
        """Length of the sensing part along the pad."""
        return CELLS_Y * self.pitch_m

    def to_metadata(self) -> dict[str, str]:
        return {
            "force_per_count_n": repr(self.force_per_count_n),
            "texel_pitch_mm": repr(self.pitch_m * 1e3),
            "cells_x": str(CELLS_X),
            "cells_y": str(CELLS_Y),
            "max_count": str(MAX_COUNT),
        }


@dataclass(frozen=True)
class PadContact:
    """Contact seen by one pad: summed force and barycenter (nan when no contact)."""

    in_contact: bool
    force_n: float
    s_m: float
    row_force_n: np.ndarray


def pad_contact(counts, layout: PadLayout, threshold_n: float) -> PadContact:
    """Contact force (sum) and position (force-weighted barycenter in s) from raw counts."""
    forces = np.asarray(counts, dtype=float) * layout.force_per_count_n
    rows = forces.sum(axis=1)
    total = float(rows.sum())
    if not (total >= threshold_n and total > 0):  # also catches nan
        return PadContact(False, total if math.isfinite(total) else 0.0, math.nan, rows)
    s = float(rows @ layout.row_s_m) / total
    return PadContact(True, total, s, rows)


@dataclass(frozen=True)
class SensorModel:
    """Forward model from a physical contact to texel counts (used by the simulated plant).

    A contact of normal force F at pad coordinate s0 is spread by the rubber as a Gaussian
    pressure profile of standard deviation ``spread_m`` along the pad; row y receives
    ``F * (Phi((s_hi - s0)/spread) - Phi((s_lo - s0)/spread))`` over its extent
    [s_lo, s_hi]; load beyond the sensing area is lost. In the plane a contact loads a
    whole row across the finger: the row's load is shared by its sensitive cells. Each
    cell then gets zero-mean Gaussian noise of ``noise_counts``, is rounded to a 12-bit
    count, saturates at 4095 and reads 0 below ``floor_counts`` (the controller's
    sensitivity threshold); insensitive cells always read 0.
    """

    spread_m: float = 0.002
    noise_counts: float = 3.0
    floor_counts: int = 12

    def __post_init__(self) -> None:
        if not (math.isfinite(self.spread_m) and self.spread_m > 0):
            raise ValueError(f"sensor spread must be > 0, got {self.spread_m!r}")
        if not (math.isfinite(self.noise_counts) and self.noise_counts >= 0):
            raise ValueError(f"sensor noise must be >= 0, got {self.noise_counts!r}")
        if not 0 <= self.floor_counts <= MAX_COUNT:
            raise ValueError(f"sensor floor must be in 0..{MAX_COUNT}, got {self.floor_counts!r}")

    def row_loads(self, layout: PadLayout, contacts) -> np.ndarray:
        """Ideal load per row (N), (13,), for an iterable of (s_m, force_n)."""
        sf = np.array([(s0, f) for s0, f in contacts if f > 0], dtype=float).reshape(-1, 2)
        if not len(sf):
            return np.zeros(CELLS_Y)
        edges_lo = (layout.row_s_m - layout.pitch_m / 2)[:, None]
        edges_hi = (layout.row_s_m + layout.pitch_m / 2)[:, None]
        s0, force = sf[:, 0], sf[:, 1]
        share = ndtr((edges_hi - s0) / self.spread_m) - ndtr((edges_lo - s0) / self.spread_m)
        return share @ force

    def counts(self, layout: PadLayout, contacts, rng: np.random.Generator | None) -> np.ndarray:
        """Texel counts (13, 6) int16 for the given contacts; ``rng`` None = noise-free."""
        mask = layout.mask
        per_cell = self.row_loads(layout, contacts) / mask.sum(axis=1)
        ideal = np.where(mask, per_cell[:, None], 0.0) / layout.force_per_count_n
        if rng is not None and self.noise_counts > 0:
            ideal = ideal + rng.normal(0.0, self.noise_counts, size=ideal.shape)
        counts = np.clip(np.rint(ideal), 0, MAX_COUNT)
        counts[counts < self.floor_counts] = 0
        counts[~mask] = 0
        return counts.astype(np.int16)

    def to_metadata(self) -> dict[str, str]:
        return {
            "spread_mm": repr(self.spread_m * 1e3),
            "noise_counts": repr(self.noise_counts),
            "floor_counts": str(self.floor_counts),
        }
