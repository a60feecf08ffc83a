"""Parameter specifications: how users name, give and read every parameter (paper units -> SI).

A :class:`ParamSpec` is the one place where a parameter's command-line and TOML key, its SI
field, its paper unit, its help, its source and its bounds are written; the command line,
config files, grids, recordings' metadata, the profile tables and the parameter classes'
validation (:func:`check_fields`) are all made from the specs.

Bounds are written in the paper unit, the unit of the key (``dt_ms`` is bounded in ms): a
value is converted to that unit (:meth:`ParamSpec.to_paper`) and then compared, and a
message quotes the bound and the value in it (:func:`as_given`), the unit the user gave.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from numbers import Integral, Real
from typing import Any

from .errors import ParameterError


@dataclass(frozen=True)
class ParamSpec:
    """One parameter as users give it: its key in paper units, how it maps to SI, its bounds.

    ``key`` is the name on the command line (as ``--key-with-dashes``), in TOML files and
    in grids; ``field`` the SI dataclass field; ``factor`` converts the paper unit to SI
    (None: not a number); ``kind`` is ``"float"``, ``"int"``, ``"str"``, ``"bool"`` or
    ``"pair"`` (two floats, proximal and distal); ``source`` says where the default comes
    from; ``choices`` the values a ``"str"`` may take.

    Bounds, in the paper unit (None: none): ``low <= value``, ``above < value``,
    ``value <= high``, ``value < below``; for a ``"pair"``, on each of its two numbers.
    ``finite`` (floats and pairs): infinity is refused (NaN always is). An ``"int"`` must
    be an integer (not a bool). ``label`` is how messages name the parameter (default: the
    key). ``optional``: None is a value (not given: its owner decides what it stands for).

    ``plausible`` is the range a physical value is believed to lie in, in the paper unit,
    with its reasons in ``source``: ``(lo, hi)`` (``math.inf`` for an open end), for a
    ``"pair"`` either one ``(lo, hi)`` for both numbers or ``((lo, hi), (lo, hi))``; None
    for a choice without a physical range (a seed, a step count). It is what a calibration
    may search and what the profile tables print; unlike the bounds, a value outside it is
    accepted.
    """

    key: str
    field: str
    kind: str
    factor: float | None = 1.0
    unit: str = ""
    help: str = ""
    source: str = ""
    choices: tuple[str, ...] = ()
    low: float | None = None
    above: float | None = None
    high: float | None = None
    below: float | None = None
    finite: bool = True
    label: str = ""
    optional: bool = False
    plausible: tuple | None = None

    def to_si(self, value: Any) -> Any:
        if value is None and self.optional:
            return None
        if self.kind == "pair":
            return tuple(float(v) * self.factor for v in value)
        if self.kind == "int":
            return int(value)
        if self.kind in ("str", "bool"):
            return value
        return float(value) * self.factor

    def to_paper(self, value: Any) -> Any:
        if value is None and self.optional:
            return None
        if self.kind == "pair":
            return tuple(v / self.factor for v in value)
        if self.factor in (None, 1):
            return value
        return value / self.factor

    # --- bounds --------------------------------------------------------------------------
    def accepts(self, value: Any) -> bool:
        """Whether ``value`` (SI) is of the spec's kind and within its bounds."""
        if value is None and self.optional:
            return True
        if self.choices:
            return isinstance(value, str) and value in self.choices
        if self.kind == "int":
            return isinstance(value, Integral) and not isinstance(value, bool) and self._within(value)
        if self.kind == "float":
            return _is_number(value) and self._within(self.to_paper(value))
        if self.kind == "pair":
            return (isinstance(value, (tuple, list)) and len(value) == 2 and all(map(_is_number, value))
                    and all(self._within(v) for v in self.to_paper(value)))
        return True

    def _within(self, v) -> bool:
        if self.kind != "int" and (math.isnan(v) or (self.finite and math.isinf(v))):
            return False
        return ((self.low is None or self.low <= v) and (self.above is None or self.above < v)
                and (self.high is None or v <= self.high) and (self.below is None or v < self.below))

    def requirement(self) -> str:
        """What :meth:`accepts` asks, in words: ``"a finite number > 0"``, ``"0.01 ... 100 ms"``."""
        if self.choices:
            return f"one of {', '.join(self.choices)}"
        span = self._span()
        if self.kind == "int":
            return f"an integer {span}".rstrip()
        if self.kind == "float" and None not in (self._lower(), self._upper()):
            return span  # two-sided: the bounds say it is finite
        pair = self.kind == "pair"
        noun = f"{'two' if pair else 'a'} {'finite ' if self.finite else ''}number{'s' if pair else ''}"
        return f"{noun} {span}".rstrip() + ("" if self.finite else " (inf allowed)")

    def _span(self) -> str:
        """The bounds as text: ``"> 0"``, ``"1 ... 1000"`` (both closed), ``"in [0, 1)"``, with
        the paper unit where a bound is not 0 and the unit is one of conversion."""
        lo, hi = self._lower(), self._upper()
        if lo and hi:
            text = (f"{lo[0]:g} ... {hi[0]:g}" if lo[1] + hi[1] == "[]"
                    else f"in {lo[1]}{lo[0]:g}, {hi[0]:g}{hi[1]}")
        else:
            text = " ".join(f"{op} {bound:g}" for bound, _, op in filter(None, (lo, hi)))
        if any(b for b in (self.low, self.above, self.high, self.below) if b is not None) \
                and self.unit and self.factor not in (None, 1):
            text += f" {self.unit}"
        return text

    def _lower(self):
        """(bound, bracket, operator) of the lower bound, or None."""
        if self.low is not None:
            return self.low, "[", ">="
        return None if self.above is None else (self.above, "(", ">")

    def _upper(self):
        """(bound, bracket, operator) of the upper bound, or None."""
        if self.high is not None:
            return self.high, "]", "<="
        return None if self.below is None else (self.below, ")", "<")

    def plausible_spans(self) -> tuple[tuple[float, float], ...]:
        """The plausible range as one ``(lo, hi)`` per number (one, or two for a pair); () without one."""
        if self.plausible is None:
            return ()
        if isinstance(self.plausible[0], (tuple, list)):
            return tuple((float(lo), float(hi)) for lo, hi in self.plausible)
        span = (float(self.plausible[0]), float(self.plausible[1]))
        return (span, span) if self.kind == "pair" else (span,)

    def plausible_text(self) -> str:
        """The plausible range as a table prints it: ``"8-40"``, ``">= 15"``, ``"100-1000, 30-300"``; ``"-"``."""
        spans = self.plausible_spans()
        if not spans:
            return "-"
        if len(set(spans)) == 1:
            spans = spans[:1]

        def one(lo, hi):
            if math.isinf(hi):
                return f">= {lo:g}"
            return f"{lo:g}" if lo == hi else f"{lo:g}-{hi:g}"
        return ", ".join(one(lo, hi) for lo, hi in spans)

    def in_plausible(self, paper_value: Any) -> bool:
        """Whether ``paper_value`` (in the paper unit) lies in the plausible range (True without one)."""
        spans = self.plausible_spans()
        if not spans:
            return True
        values = tuple(paper_value) if self.kind == "pair" else (paper_value,)
        return all(lo - 1e-9 * abs(lo) <= v <= hi + 1e-9 * abs(hi) for v, (lo, hi) in zip(values, spans))

    def given(self, value: Any) -> str:
        """``value`` (SI) as users give it, in the paper unit (for messages)."""
        if (self.kind not in ("float", "pair") or self.factor in (None, 1)
                or not (_is_number(value) or (isinstance(value, tuple) and all(map(_is_number, value))))):
            return repr(value)
        paper = self.to_paper(value)
        text = f"({', '.join(f'{v:.12g}' for v in paper)})" if self.kind == "pair" else f"{paper:.12g}"
        return f"{text} {self.unit}".rstrip()

    def check(self, value: Any, prefix: str = "") -> None:
        """ParameterError (field ``prefix + key``) unless :meth:`accepts` ``value``."""
        if not self.accepts(value):
            raise ParameterError(f"{self.label or self.key} must be {self.requirement()}, "
                                                    f"got {self.given(value)}", field=prefix + self.key)


def _is_number(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool)


def check_fields(params, specs: tuple[ParamSpec, ...], prefix: str = "") -> None:
    """Validate every field of ``params`` (a dataclass) that ``specs`` name, in table order.

    The one bounds check of every parameter class (called from its ``__post_init__``, which
    adds by hand only the checks that relate two fields). Raises ParameterError with field
    ``prefix + key`` (e.g. ``"plant.dt_ms"``) and a message that names the parameter, says
    what it must be and quotes the value in the unit it was given in.
    """
    for spec in specs:
        spec.check(getattr(params, spec.field), prefix)


def as_given(specs: tuple[ParamSpec, ...], key: str, value: Any) -> str:
    """``value`` (SI) of the parameter ``key`` as users give it, in its paper unit (for messages)."""
    spec = next((s for s in specs if s.key == key), None)
    return repr(value) if spec is None else spec.given(value)


def apply_specs(base, specs: tuple[ParamSpec, ...], values: dict[str, Any]):
    """``base`` (a frozen dataclass) with ``values`` (paper units, keys of ``specs``) applied.

    Values must already have their kind (:func:`tactile_cli.run.options.normalise`); None is
    skipped. Raises ParameterError (field = the key) for an unknown key; the dataclass
    validates the values.
    """
    by_key = {s.key: s for s in specs}
    changes = {}
    for key, value in values.items():
        if value is None:
            continue
        spec = by_key.get(key)
        if spec is None:
            raise ParameterError(f"unknown parameter {key!r}", field=key)
        changes[spec.field] = spec.to_si(value)
    return replace(base, **changes)
