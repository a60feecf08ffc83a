"""What both plant profiles share in their parameters: the limits of a run's time steps and
solver, the parameter rows they have in common, and the check that a time is a whole number
of physics steps. No physics engine is imported here.
"""

from __future__ import annotations

import math

from ..errors import ParameterError
from ..specs import ParamSpec

#: guards against values that only make a run endless (Chipmunk's default is 10 iterations)
MAX_SOLVER_ITERATIONS = 1000
#: the longest iteration period (s): a command every 10 s of simulated time
MAX_PERIOD_S = 10.0
#: the physics step's range (s): below, a run takes millions of steps an iteration; above,
#: an iteration is a handful of steps (each profile's converged step is far below: Profile.converged_dt_s)
MIN_DT_S, MAX_DT_S = 1e-5, 0.1

_MS = 1e-3
#: the physics step, as both profiles' tables name and bound it
DT_SPEC = ParamSpec("dt_ms", "dt_s", "float", _MS, "ms", "physics step",
                    "converged: every figure of python -m benchmarks converge agrees with 0.25 and 0.125 ms",
                    low=MIN_DT_S / _MS, high=MAX_DT_S / _MS)
LINK_WIDTH_SPEC = ParamSpec("link_width_mm", "link_width_m", "float", _MS, "mm", "proximal link width",
                            "public mesh (estimate)", above=0)
FRICTION_SPEC = ParamSpec("friction", "friction", "float", 1.0, "", "pad-object friction coefficient of the plant",
                          "project choice (rubber on plastic; the controller assumes 0.4)", above=0)
SOLVER_SPEC = ParamSpec("solver_iterations", "solver_iterations", "int", 1, "", "pymunk solver iterations",
                        "converged: with 30, every figure of python -m benchmarks converge agrees at the default "
                        "step with the smaller steps", low=1, high=MAX_SOLVER_ITERATIONS)
#: the longest period (ms) a table bounds a motion time or an iteration period by
MAX_PERIOD_MS = MAX_PERIOD_S / _MS


def check_whole_steps(key: str, time_s: float, dt_s: float, at_least_one: bool = True) -> None:
    """ParameterError (field ``plant.KEY``) unless ``time_s`` is a whole number of physics
    steps ``dt_s`` (and, with ``at_least_one``, at least one)."""
    if at_least_one and not time_s >= dt_s:
        raise ParameterError(f"{key} must be at least one physics step ({dt_s / _MS:g} ms), "
                                             f"got {time_s / _MS:.12g} ms", field=f"plant.{key}")
    steps = time_s / dt_s
    if not (math.isfinite(steps) and abs(steps - round(steps)) < 1e-9):
        raise ParameterError(f"{key} must be a whole multiple of the physics step "
                                             f"({dt_s / _MS:g} ms), got {time_s / _MS:.12g} ms", field=f"plant.{key}")
