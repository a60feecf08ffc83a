"""The distal DSA 9205 tactile pad as the controller sees it: texel grid, mask, calibration, contact.

Layout (SDHLibrary ``dsa.h``, the ROS simulated sensor): 6 cells across the finger (x) by 13 along it (y), pitch 3.4 mm, texel
index ``y * 6 + x``, row ``y = 0`` nearest the fingertip. Row ``y`` is centred at pad
coordinate ``s = pitch * (12 - y + 0.5)``. The 10 insensitive cells sit at the tapered tip:
row 0 keeps its 2 middle cells, rows 1-3 their 4 middle cells (68 sensitive cells).

What the controller sees, as on the real hand: the contact force is the sum of the texel
forces and the contact point is the force-weighted barycenter of the texel centres in s,
taken back onto the pad surface by the hand's FK. Frames of counts are ``(13, 6)`` arrays
indexed ``[y, x]``. The simulated sensor (contacts -> counts) is
:mod:`tactile_cli.plant.ideal.sensor`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

CELLS_X = 6
CELLS_Y = 13
MAX_COUNT = 4095


@dataclass(frozen=True)
class PadLayout:
    """Geometry and calibration of one distal pad (SI units): texel pitch and force per count."""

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


def pad_reading(counts, layout: PadLayout, threshold_n: float) -> tuple[bool, float, float]:
    """:func:`pad_contact` without the row forces: ``(in_contact, force_n, s_m)``, floats."""
    rows = np.multiply(counts, layout.force_per_count_n, dtype=float).sum(axis=1)
    total = float(rows.sum())
    if not (total >= threshold_n and total > 0):  # also catches nan
        return False, total if math.isfinite(total) else 0.0, math.nan
    return True, total, float(rows.dot(layout.row_s_m)) / total  # the inner product of `rows @ row_s_m`


class ContactRuns:
    """Per pad, the samples without contact and the times it lost contact (runs of such
    samples), counted one sample at a time (:meth:`add`)."""

    def __init__(self):
        self.lost = [0, 0]
        self.liftoffs = [0, 0]
        self._off = [False, False]

    def add(self, in1: bool, in2: bool) -> None:
        for i, inside in enumerate((in1, in2)):
            off = not inside
            self.lost[i] += off
            self.liftoffs[i] += off and not self._off[i]
            self._off[i] = off

    def text(self, noun: str = "sample") -> str:
        """``"f1 lost contact 2 times (5 samples)"`` for each pad that did; "" when none did."""
        return "; ".join(f"f{i + 1} lost contact {n} time{'s' if n != 1 else ''} ({m} {noun}{'s' if m != 1 else ''})"
                         for i, (n, m) in enumerate(zip(self.liftoffs, self.lost)) if n)
