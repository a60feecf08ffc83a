"""Plant profiles by name: which hand and pads a run simulates, with their parameter tables.

* ``sdh2`` (the default, :mod:`tactile_cli.plant.sdh2.profile`): the SDH2's synchronised,
  restarted point-to-point moves (:mod:`tactile_cli.plant.sdh2.servo`), compliant joints and
  hysteretic, stiffening pad rubber (:class:`~tactile_cli.plant.sdh2.params.SDH2Params`), and
  the DSA 9205 pads with offsets, drift, threshold, gain mismatch, response lag, creep,
  hysteresis and their own frame clock (:class:`~tactile_cli.plant.sdh2.dsa.DSAModel`);
* ``ideal`` (:mod:`tactile_cli.plant.ideal.profile`): the project's first plant (at the 2 ms step it was made with, the same readings as before the profiles):
  smoothstep servo ramps, series-elastic joints, a noise-and-floor texel model
  (:class:`~tactile_cli.plant.ideal.params.PlantParams`,
  :class:`~tactile_cli.plant.ideal.sensor.SensorModel`).

Each is a :class:`~tactile_cli.plant.profile.Profile`: an object with its parameter classes
and tables, its loop, its blind grasp and its sensor metadata. :func:`profile_for` finds the
profile of parameter objects by asking each profile. Each profile's ParamSpec tables are
the one source of names, units, bounds and sources of its parameters;
``python -m tactile_cli.plant.profiles`` prints them as Markdown, with the defaults.
"""

from __future__ import annotations

import sys

from ..specs import ParamSpec
from .ideal.profile import IDEAL
from .profile import Profile, paper_value
from .sdh2.profile import SDH2

PROFILES: dict[str, Profile] = {profile.name: profile for profile in (SDH2, IDEAL)}
DEFAULT_PROFILE = "sdh2"
NAMES = tuple(PROFILES)

__all__ = ["DEFAULT_PROFILE", "NAMES", "PROFILES", "Profile", "markdown_table", "paper_value", "profile_for",
           "sensor_metadata", "spec_union"]


def profile_for(plant=None, sensor=None) -> Profile | None:
    """The first profile (in :data:`PROFILES` order) whose parameter objects ``plant`` and
    ``sensor`` are (None: not given), each profile asked (:meth:`Profile.owns`); None if none is."""
    return next((profile for profile in PROFILES.values() if profile.owns(plant, sensor)), None)


def sensor_metadata(sensor) -> dict[str, str]:
    """A simulated sensor's parameters as a recording keeps them (``tactile.sensor`` and the
    ``sensor.`` keys of ``tactile.run``): its profile's :meth:`Profile.sensor_metadata`."""
    profile = profile_for(sensor=sensor) if sensor is not None else None
    if profile is None:
        raise ValueError(f"sensor {type(sensor).__name__} is no plant profile's")
    return profile.sensor_metadata(sensor)


def spec_union(kind: str) -> tuple[ParamSpec, ...]:
    """Every profile's plant (``kind="plant"``) or sensor specs, one per key (for typing keys)."""
    out: dict[str, ParamSpec] = {}
    for profile in PROFILES.values():
        for spec in (profile.plant_specs if kind == "plant" else profile.sensor_specs):
            known = out.setdefault(spec.key, spec)
            if (known.kind, known.factor) != (spec.kind, spec.factor):
                raise RuntimeError(f"{kind}.{spec.key} has two meanings")
    return tuple(out.values())


def markdown_table(profile: Profile, kind: str) -> str:
    """The parameters of one profile's plant or sensor: key, unit, default, plausible range,
    meaning, source."""
    specs = profile.plant_specs if kind == "plant" else profile.sensor_specs
    base = profile.plant_class() if kind == "plant" else profile.sensor_class()
    lines = ["| key | unit | default | plausible | meaning | source |", "|---|---|---:|---|---|---|"]
    for spec in specs:
        value = paper_value(spec, getattr(base, spec.field))
        text = ", ".join(f"{v:.4g}" for v in value) if isinstance(value, tuple) else (
            f"{value:.4g}" if isinstance(value, float) else str(value))
        lines.append(f"| `{spec.key}` | {spec.unit} | {text} | {spec.plausible_text()} | {spec.help} | "
                     f"{spec.source} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    for profile in PROFILES.values():
        for kind in ("plant", "sensor"):
            print(f"\n`{profile.name}` [{kind}]\n")
            print(markdown_table(profile, kind))
    return 0


if __name__ == "__main__":
    sys.exit(main())
