"""What a plant profile is: the hand and pads a run simulates, as one object with behaviour.

A profile (the registry by name is :mod:`~tactile_cli.plant.profiles`) owns its parameter
classes and their tables (the defaults of its classes are the profile's), says how its
fingers are built (with a pad-rubber body or without), makes the loop that moves its
servos, steps the physics and reads its sensor for one plant (:meth:`Profile.loop`),
tunes the blind grasp for itself (:meth:`Profile.grasp`) and writes its sensor model's
metadata. :class:`~tactile_cli.plant.world.Plant` delegates to it; nothing outside the
profiles asks which profile a parameter object belongs to (:meth:`Profile.owns`).

A loop (:class:`~tactile_cli.plant.ideal.loop.IdealLoop`,
:class:`~tactile_cli.plant.sdh2.loop.SDH2Loop`) has ``command(q_target, stop_first)``,
``advance(n)`` (``n`` physics steps; the plant counts its steps and its time),
``measure()`` (a :class:`~tactile_cli.model.records.Measurement`), ``truth_contacts(pad)``
(the contacts the truth record averages) and ``encoder_resolution_rad`` (0: exact). No
physics engine is imported here.
"""

from __future__ import annotations

from ..specs import ParamSpec


def paper_value(spec: ParamSpec, value):
    """A parameter's SI value in its paper unit (as the recordings and the tables print it)."""
    if spec.kind == "pair":
        return tuple(v * (1.0 / spec.factor) for v in value)
    if spec.kind in ("str", "bool", "int") or spec.factor in (None, 1, 1.0):
        return value
    return value * (1.0 / spec.factor)


class Profile:
    """A plant profile: subclasses set the class attributes and make the loop.

    ``name`` is how users choose it (``--plant``, ``plant = ...``), ``help`` one line about it;
    ``plant_class`` / ``sensor_class`` its parameter classes and ``plant_specs`` /
    ``sensor_specs`` their tables; ``rubber`` whether each finger's pad surface is a body of
    its own, held by the pad rubber; ``converged_dt_s`` the largest physics step at which
    every figure of the claim experiment's paired design agrees with those of the smaller
    steps (``python -m benchmarks converge``, measured at the profile's defaults): the
    default step, and the largest a calibration accepts.
    """

    name: str
    help: str
    plant_class: type
    plant_specs: tuple[ParamSpec, ...]
    sensor_class: type
    sensor_specs: tuple[ParamSpec, ...]
    rubber: bool = False
    converged_dt_s: float

    def defaults(self):
        """(plant parameters, sensor parameters) with the profile's defaults."""
        return self.plant_class(), self.sensor_class()

    def owns(self, plant=None, sensor=None) -> bool:
        """Whether ``plant`` and ``sensor`` (None: not given) are this profile's parameter objects."""
        return ((plant is None or isinstance(plant, self.plant_class))
                and (sensor is None or isinstance(sensor, self.sensor_class)))

    def check(self, plant, sensor) -> None:
        """ParameterError where ``plant`` and ``sensor`` (this profile's) do not fit together: none here."""

    def loop(self, plant, q_open):
        """The loop of ``plant`` (its motors start at ``q_open``, rad, (4,)), see the module docstring."""
        raise NotImplementedError

    def grasp(self, base):
        """The blind grasp's parameters for this profile, from the defaults ``base`` (a frozen
        :class:`~tactile_cli.run.config.GraspParams`): here, ``base`` itself."""
        return base

    def hand_calibration(self, plant, sensor, layout):
        """The nominal hand calibration of this simulated hand (a
        :class:`~tactile_cli.estimation.calibration.HandCalibration`: what a user who
        calibrated it well would measure, from ``plant``'s and ``sensor``'s nominal figures,
        not from the pads' per-texel draws) and the curvature estimate that measures best on
        it; ``layout`` is the pad layout."""
        raise NotImplementedError

    def sensor_metadata(self, sensor) -> dict[str, str]:
        """The sensor model's parameters as a recording keeps them: paper units, one key per
        entry of the sensor table, each value its ``repr``."""
        return {spec.key: repr(paper_value(spec, getattr(sensor, spec.field))) for spec in self.sensor_specs}

    def __repr__(self) -> str:
        return f"<plant profile {self.name}>"
