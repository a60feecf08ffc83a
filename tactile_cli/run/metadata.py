"""The metadata a simulated run's recording starts with: every parameter that shaped it.

:func:`run_metadata` writes the ``tactile.*`` records of :mod:`tactile_cli.recording.metadata`
(which decodes them, with everything a recording of a real hand has) for one
:class:`~tactile_cli.run.config.RunConfig`: ``tactile.run`` from :func:`encode_run`, the pad
calibration with the simulated sensor model's parameters, the hand geometry and the numeric
platform (:func:`tactile_cli.recording.platform.fingerprint`).
"""

from __future__ import annotations

import json
from dataclasses import asdict

from .. import __version__
from ..model.objects import ObjectSpec
from ..plant.profiles import sensor_metadata
from ..recording.metadata import META_FORMAT, META_HAND, META_PLATFORM, META_RUN, META_SENSOR, encode_hand, encode_sensor
from ..recording.platform import fingerprint
from ..recording.schema import FORMAT_VERSION
from .config import RunConfig, format_protocol


def _object_metadata(spec: ObjectSpec) -> dict[str, str]:
    return {
        "object": spec.name,
        "object_kind": spec.kind,
        "object_width_mm": repr(spec.width_m * 1e3),
        "object_height_mm": repr(spec.height_m * 1e3),
        "object_mass_g": repr(spec.mass_kg * 1e3),
        "object_corner_radius_mm": repr(spec.corner_radius_m * 1e3),
        "object_vertices_mm": json.dumps([[x * 1e3, y * 1e3] for x, y in spec.vertices_m]),
        "object_source": spec.source,
    }


def encode_run(config: RunConfig) -> dict[str, str]:
    """``tactile.run`` of a run: every parameter that shaped it."""
    meta = {
        "tool_version": __version__,
        "seed": str(config.seed),
        "protocol": format_protocol(config.protocol),
        "max_iterations_per_segment": str(config.max_iterations_per_segment),
        "drop_distance_mm": repr(config.drop_distance_m * 1e3),
        "plant": config.profile,
    }
    if config.curvatures != "estimated":  # an ablation, said (a recording without the key used its estimates)
        meta["curvatures"] = config.curvatures
    meta.update({f"controller.{k}": repr(v) for k, v in config.controller.as_dict().items()})
    meta.update({f"paper.{k}": repr(v) for k, v in config.controller.to_paper_units().items()})
    meta.update({f"plant.{k}": repr(v) for k, v in asdict(config.plant).items()})
    meta.update({f"sensor.{k}": v for k, v in sensor_metadata(config.sensor).items()})
    meta.update({f"grasp.{k}": repr(v) for k, v in asdict(config.grasp).items()})
    meta.update(_object_metadata(config.spec))
    return meta


def run_metadata(config: RunConfig) -> dict[str, dict[str, str]]:
    """All metadata records a ``simulate`` recording starts with, in file order."""
    return {META_FORMAT: {"format_version": FORMAT_VERSION}, META_RUN: encode_run(config),
            META_SENSOR: {**encode_sensor(config.layout), **sensor_metadata(config.sensor)},
            META_HAND: encode_hand(config.hand), META_PLATFORM: fingerprint()}
