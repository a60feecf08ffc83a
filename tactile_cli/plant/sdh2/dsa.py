"""The DSA 9205 pads of the ``sdh2`` profile: pressure to counts, texel by texel, frame by frame.

A frame is taken every ``frame_period_s`` on the sensor's own clock. For each frame the
physical contacts on a pad (averaged over the last ``frame_integration_s``) are spread by
the rubber along the pad (Gaussian, ``spread_m``) and shared by each row's sensitive
cells, giving a pressure per texel (force over the texel area). Then, per texel, vectorised
over both pads:

1. dead zone: ``u = max(0, p - dead_zone)``;
2. response: two first-order lags in series, ``1 / ((1 + s c T1)(1 + s c T2))`` (``c`` the
   response scale), exact for an input held over the frame (the aperiodic PT2 of the
   public step fits);
3. creep: a slow state ``c' = (A y - c) / tau_c`` with ``A / tau_c`` = the creep rate, so a
   held load drifts up by ``creep_rate`` of its reading per second at first;
4. hysteresis: ``z`` in [-1, 1] follows the signal's changes over ``hysteresis_width``
   (-1 while it rises, +1 while it falls) and the signal is scaled by ``1 + h z``;
5. per-texel gain ``g (1 + mismatch e)``, ``e`` standard normal, fixed for the pad (the
   second pad's gain also scaled by ``pad_gain_ratio``);
6. offset: a per-texel no-load reading, uniform up to the pad's no-load maximum, which
   drifts with temperature; Gaussian noise; the matrix threshold (counts below it read 0);
   12-bit rounding and saturation at 4095; insensitive cells read 0.

The insensitive cells are the sensor's own (:data:`DSA_MASK`, the DSACON32m's static mask):
the outer two columns of the five rows nearest the tip.

Per-texel gains and offsets come from ``texel_seed`` (one hand, the same in every run);
noise from the run's generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from ...model.pad import CELLS_X, CELLS_Y, MAX_COUNT, PadLayout
from ...specs import ParamSpec, check_fields
from ..texels import RowEdges, quantise, row_loads_pair


def _dsa_mask() -> np.ndarray:
    mask = np.ones((CELLS_Y, CELLS_X), dtype=bool)
    mask[0:5, [0, 5]] = False
    mask.setflags(write=False)
    return mask


#: the distal pad's sensitive cells, bool (13, 6) indexed [y, x] (row 0 nearest the tip): the
#: ``static_mask`` the DSACON32m reports for its distal matrices (recorded in the headers of
#: peter-kiechle/tactile-sensors' recordings): columns 0 and 5 of rows 0-4 are insensitive, 68 cells sense
DSA_MASK = _dsa_mask()


@dataclass(frozen=True)
class DSAModel:
    """Parameters of the simulated DSA 9205 pads (SI: Pa, s; counts); sources in :data:`DSA_SPECS`."""

    frame_period_s: float = 0.032
    frame_integration_s: float = 0.006
    spread_m: float = 0.0015
    gain_counts_per_pa: float = MAX_COUNT / 250e3
    dead_zone_pa: float = 9.2e3
    gain_mismatch: float = 0.1
    pad_gain_ratio: float = 1.0
    offset_max_counts: float = 48.2
    offset_drift_counts_per_c: float = 0.20
    temperature_c: float = 37.0
    temperature_rate_c_per_s: float = 0.26 / 60.0
    noise_counts: float = 2.0
    threshold_counts: int = 100
    response_slow_s: float = 0.55
    response_fast_s: float = 0.10
    response_scale: float = 0.5
    creep_rate_per_s: float = 0.017
    creep_time_s: float = 30.0
    hysteresis: float = 0.05
    hysteresis_width_pa: float = 2.0e3
    texel_seed: int = 0

    def __post_init__(self) -> None:
        check_fields(self, DSA_SPECS, "sensor.")

    def offset_max(self, time_s: float) -> float:
        """The pads' no-load maximum (counts) at ``time_s`` into the run (temperature drift)."""
        temperature = self.temperature_c + self.temperature_rate_c_per_s * time_s
        return max(0.0, self.offset_max_counts + self.offset_drift_counts_per_c * temperature)


def texel_pressures(model: DSAModel, layout: PadLayout, contacts) -> np.ndarray:
    """Pressure per texel (Pa), (13, 6), of contacts [(s_m, force_n), ...] on one pad."""
    return PressureModel(model, layout)(contacts)


class PressureModel:
    """:func:`texel_pressures` with the layout's constants computed once (the same numbers)."""

    def __init__(self, model: DSAModel, layout: PadLayout):
        self.spread = model.spread_m
        self.mask = DSA_MASK
        self.lo = (layout.row_s_m - layout.pitch_m / 2)[:, None]
        self.hi = (layout.row_s_m + layout.pitch_m / 2)[:, None]
        self.cells = self.mask.sum(axis=1)
        self.area = layout.pitch_m * layout.pitch_m
        self.edges = RowEdges(self.lo, self.hi)

    def pair(self, contacts1, contacts2) -> np.ndarray:
        """Both pads' pressures (Pa), (2, 13, 6): ``self(contacts1)`` and ``self(contacts2)``,
        the same numbers in fewer numpy calls."""
        loads = row_loads_pair(self.edges, self.spread, contacts1, contacts2)
        return np.where(self.mask, (loads / self.cells / self.area)[..., None], 0.0)

    def __call__(self, contacts) -> np.ndarray:
        sf = np.array([(s0, f) for s0, f in contacts if f > 0], dtype=float).reshape(-1, 2)
        if not len(sf):
            return np.zeros(self.mask.shape)
        share = ndtr((self.hi - sf[:, 0]) / self.spread) - ndtr((self.lo - sf[:, 0]) / self.spread)
        per_cell = (share @ sf[:, 1]) / self.cells / self.area
        return np.where(self.mask, per_cell[:, None], 0.0)


class DSAPads:
    """The state of both distal pads (index 0 = f1, 1 = f2) between frames."""

    def __init__(self, model: DSAModel, layout: PadLayout):
        self.model, self.layout = model, layout
        hand = np.random.default_rng(model.texel_seed)
        shape = (2, CELLS_Y, CELLS_X)
        self.gain = model.gain_counts_per_pa * np.clip(1.0 + model.gain_mismatch * hand.standard_normal(shape),
                                                        0.1, None)
        if model.pad_gain_ratio != 1.0:
            self.gain[1] *= model.pad_gain_ratio
        self.offset_unit = hand.uniform(0.0, 1.0, shape)
        self.mask = np.broadcast_to(DSA_MASK, shape)
        self.insensitive = ~DSA_MASK  # (13, 6), broadcast over the pads
        self.x1 = np.zeros(shape)
        self.x2 = np.zeros(shape)
        self.creep = np.zeros(shape)
        self.z = np.ones(shape)
        self.last = np.zeros(shape)
        self.t_s: float | None = None

    def update(self, t_s: float, pressures: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        """Advance to ``t_s`` with ``pressures`` (Pa, (2, 13, 6)) held since the last frame;
        the frame's counts, int16 (2, 13, 6). ``rng`` None = noise-free."""
        signal = self.advance(t_s, pressures)
        return self.read(t_s, signal, self.noise(rng))

    def advance(self, t_s: float, pressures: np.ndarray) -> np.ndarray:
        """The pads' state at a frame at ``t_s`` (the first three stages and the hysteresis):
        the frame's signal (Pa, (2, 13, 6)) for :meth:`read`."""
        m = self.model
        h = m.frame_period_s if self.t_s is None else max(t_s - self.t_s, 0.0)
        self.t_s = t_s
        # in place where a temporary is used once; each product and sum as written in the docstring's
        # order (a + b and a * b commute exactly; nothing is regrouped)
        u = pressures - m.dead_zone_pa
        np.maximum(u, 0.0, out=u)
        t1, t2 = m.response_slow_s * m.response_scale, m.response_fast_s * m.response_scale
        a1 = math.exp(-h / t1) if t1 > 0 else 0.0
        a2 = math.exp(-h / t2) if t2 > 0 else 0.0
        d1 = self.x1 - u
        if t1 > 0 and t2 > 0 and abs(t1 - t2) > 1e-12:
            amp = d1 * (t1 / (t1 - t2))
            rest = self.x2 - u
            rest -= amp
            rest *= a2  # (x2 - u - amp) a2
            amp *= a1
            amp += u
            amp += rest
            self.x2 = amp  # u + amp a1 + (x2 - u - amp) a2
        elif t1 > 0 and t2 > 0:  # equal time constants
            self.x2 = u + ((self.x2 - u) + d1 * h / t1) * a1
        else:  # one lag (or none): the remaining one acts on u directly
            a = a1 if t1 > 0 else a2
            self.x2 = u + (self.x2 - u) * a
        d1 *= a1
        d1 += u
        self.x1 = d1  # u + (x1 - u) a1
        y = self.x2
        if m.creep_rate_per_s > 0:
            drift = y * (m.creep_rate_per_s * m.creep_time_s)
            drift -= self.creep
            drift *= 1.0 - math.exp(-h / m.creep_time_s)
            self.creep += drift  # (r T y - creep) (1 - exp(-h / T))
        signal = y + self.creep
        if m.hysteresis > 0:
            change = signal - self.last
            change /= m.hysteresis_width_pa
            z = self.z - change
            np.minimum(np.maximum(z, -1.0, out=z), 1.0, out=z)  # np.clip(z, -1, 1)
            self.z = z
            self.last = signal
            scale = z * m.hysteresis
            scale += 1.0
            scale *= signal
            signal = scale  # signal (1 + h z)
        return signal

    def noise(self, rng: np.random.Generator | None) -> np.ndarray | None:
        """A frame's Gaussian noise (counts, (2, 13, 6)), drawn from ``rng``; None without."""
        if rng is not None and self.model.noise_counts > 0:
            return rng.normal(0.0, self.model.noise_counts, size=self.gain.shape)
        return None

    def read(self, t_s: float, signal: np.ndarray, noise: np.ndarray | None) -> np.ndarray:
        """A frame's counts, int16 (2, 13, 6): gain, offset, ``noise``, threshold, 12 bits."""
        m = self.model
        counts = self.gain * signal + self.offset_unit * m.offset_max(t_s)
        if noise is not None:
            counts = counts + noise
        return quantise(counts, m.threshold_counts, self.insensitive)


_K = 1e3
#: the ``sdh2`` sensor's parameters as users set them (``[sensor]`` tables, ``sensor.KEY`` in grids)
DSA_SPECS = (
    ParamSpec("frame_period_ms", "frame_period_s", "float", 1e-3, "ms", "tactile frame period (own clock)",
              "peter-kiechle/tactile-sensors recordings: frames every 32.0 ms (SDHLibrary dsa.h SetFramerate: "
              "at most 30 frames/s)", above=0, plausible=(32, 34)),
    ParamSpec("frame_integration_ms", "frame_integration_s", "float", 1e-3, "ms",
              "time over which a frame averages the contact", "assumed 6 ms: no public figure (a frame's scan)",
              low=0, plausible=(0, 32)),
    ParamSpec("spread_mm", "spread_m", "float", 1e-3, "mm",
              "Gaussian spread of a contact by the pad rubber",
              "peter-kiechle/tactile-sensors calibration imprints: 1.5-2.3 mm of spread beyond a 10.5 mm stamp "
              "(an upper bound: placing and tilt included); the smaller end", above=0, plausible=(0.5, 2)),
    ParamSpec("gain_counts_per_kpa", "gain_counts_per_pa", "float", 1.0 / _K, "counts/kPa",
              "texel gain at the sensitivity of the paper's hand",
              "the paper: a texel registers up to 3 N; the datasheet's 250 kPa full scale (4095 counts over a "
              "3.4 mm texel, as the controller's calibration); peter-kiechle/tactile-sensors: 44-60 counts/kPa at "
              "sensitivity 1.0, about half at 0.5", above=0, plausible=(16.4, 60)),
    ParamSpec("dead_zone_kpa", "dead_zone_pa", "float", _K, "kPa", "pressure below which a texel does not respond",
              "peter-kiechle/tactile-sensors pressure calibration: K = 10.90 P - 75 is zero at 6.9 kPa, at 9.2 kPa "
              "with the mean offset; the summed counts' offsets 0.8-1.0 N over the 1.1 cm^2 stamp: 7.2-9.1 kPa",
              low=0, plausible=(6.9, 9.2)),
    ParamSpec("gain_mismatch", "gain_mismatch", "float", 1.0, "", "texel-to-texel gain spread (relative std)",
              "assumed 10 %: no public figure (Sanchez-Duran et al. 2015 describe mismatch)", low=0,
              plausible=(0.05, 0.2)),
    ParamSpec("pad_gain_ratio", "pad_gain_ratio", "float", 1.0, "", "gain of the second pad relative to the first",
              "assumed 1: the paper's hand is not measured; in two-finger grasps of peter-kiechle/tactile-sensors "
              "one distal pad reads 2.1-2.9 times the other (a share may be contact beside the sensing cells)",
              above=0, plausible=(0.34, 1)),
    ParamSpec("offset_max_counts", "offset_max_counts", "float", 1.0, "counts",
              "no-load maximum of a pad at 0 deg C (texel offsets uniform below it)",
              "peter-kiechle/tactile-sensors calibration_temperature_noise.xml, distal pads: 45.3, 51.0", low=0,
              plausible=(45.3, 51.0)),
    ParamSpec("offset_drift_counts_per_c", "offset_drift_counts_per_c", "float", 1.0, "counts/degC",
              "no-load drift with temperature", "same file, distal pads: 0.17, 0.23 counts/degC",
              plausible=(0.17, 0.23)),
    ParamSpec("temperature_c", "temperature_c", "float", 1.0, "degC", "distal motor temperature at the start",
              "peter-kiechle/tactile-sensors rising_temperature: distal motors near 37 degC (approximate); its "
              "calibration series at about 27, 35 and 42-45 degC", plausible=(27, 45)),
    ParamSpec("temperature_rate_c_per_min", "temperature_rate_c_per_s", "float", 1.0 / 60.0, "degC/min",
              "warm-up during a run", "same plot: about 20 to 37 degC in 65 min", plausible=(0, 0.3)),
    ParamSpec("noise_counts", "noise_counts", "float", 1.0, "counts", "Gaussian noise per texel",
              "assumed 2: no public figure; the no-load maxima scatter 0.7-0.9 counts about their line", low=0,
              plausible=(0.7, 4)),
    ParamSpec("threshold_counts", "threshold_counts", "int", 1, "counts", "matrix threshold: counts below read 0",
              "peter-kiechle/tactile-sensors measuring_record: Threshold 100 (user-set; SDHLibrary's contact "
              "thresholds 10)", low=0, high=MAX_COUNT, plausible=(10, 150)),
    ParamSpec("response_slow_s", "response_slow_s", "float", 1.0, "s", "step response, slow time constant T1",
              "fit to the decoded room-temperature step fits of pressure_calibration.py "
              "(50 % at 0.48 s, 92 % at 1.5 s; an upper bound: weights placed by hand)", low=0,
              plausible=(0.55, 0.55)),
    ParamSpec("response_fast_s", "response_fast_s", "float", 1.0, "s", "step response, fast time constant T2",
              "same fit", low=0, plausible=(0.10, 0.10)),
    ParamSpec("response_scale", "response_scale", "float", 1.0, "",
              "the pads' response time as a share of that fit (which is an upper bound)",
              "fitted to Table I without curvatures (python -m tactile_cli.experiment.calibrate); range: the fit's "
              "50 % time of 0.48 s, less up to 0.3 s of placing a weight by hand, up to all of it", low=0,
              plausible=(0.375, 1.0)),
    ParamSpec("creep_rate_per_s", "creep_rate_per_s", "float", 1.0, "1/s",
              "drift of a held load's reading, relative, per second",
              "peter-kiechle/tactile-sensors calibration, summed counts at operating temperature: +8-9 % from 5 "
              "to 10 s (1.7 %/s; the PT2 fits' drift terms 2.4-2.6 %/s)", low=0, plausible=(0.01, 0.03)),
    ParamSpec("creep_time_s", "creep_time_s", "float", 1.0, "s", "time constant over which creep saturates",
              "assumed 30 s: no public figure; longer than the 15 s imprints whose drift stayed linear", above=0,
              plausible=(15, math.inf)),
    ParamSpec("hysteresis", "hysteresis", "float", 1.0, "",
              "reading on rising load (1 - h), on falling load (1 + h), relative", "assumed 5 %: no public figure",
              low=0, below=1, plausible=(0, 0.1)),
    ParamSpec("hysteresis_width_kpa", "hysteresis_width_pa", "float", _K, "kPa",
              "pressure change over which the reading switches branch", "project choice", above=0),
    ParamSpec("texel_seed", "texel_seed", "int", 1, "", "seed of the pads' per-texel gains and offsets (one hand)",
              "project choice", low=0),
)
