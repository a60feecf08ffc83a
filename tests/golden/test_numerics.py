"""The other numeric environment of ``.ci/run`` really computes other floats.

``.ci/run`` runs ``tests/golden`` a second time under
``python -m tactile_cli.recording.platform --other-numerics`` (numpy limited to its baseline
kernels, glibc's libm without its FMA/AVX2 variants), with ``TACTILE_OTHER_NUMERICS=1``.
There the cross-platform comparisons must still pass, the bit-exact ones must skip, and
these tests check that the environment changes the kernels the code's floats go through
(otherwise the second pass would prove nothing) and that a sample's controller replay
agrees within the tolerance across the two.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from tactile_cli.recording import read_recording
from tactile_cli.recording.platform import NUMERIC_ENVIRONMENT

from .compare import first_difference, same_bits
from .test_samples import SAMPLES, replay

OTHER = os.environ.get("TACTILE_OTHER_NUMERICS") == "1"


#: what the code's floats go through: numpy's vector kernels and glibc's libm (pymunk's C and
#: Python's math call it), over many arguments
_KERNELS = (
    "import hashlib, math, sys; import numpy as np; "
    "x = np.random.default_rng(0).uniform(-10, 10, 200000); "
    "parts = [np.sin(x), np.cos(x), np.exp(x / 4), np.arctan2(x, x[::-1]), "
    "np.array([math.sin(v) for v in x[:20000]]), np.array([math.atan2(v, 1.3) for v in x[:20000]])]; "
    "print(' '.join(hashlib.sha256(p.tobytes()).hexdigest() for p in parts))")


def _run(code: str, env: dict) -> str:
    root = Path(__file__).resolve().parents[2]
    return subprocess.run([sys.executable, "-c", code], check=True, env=env, cwd=root, capture_output=True,
                          text=True).stdout


@pytest.mark.skipif(not OTHER, reason="only in the other numeric environment of .ci/run")
def test_the_other_numeric_environment_changes_the_kernels_the_code_uses():
    """numpy's and libm's transcendental kernels give other floats here than natively (as on a
    CPU without these features), so the golden tests' second pass compares other floats."""
    native_env = {k: v for k, v in os.environ.items() if k not in NUMERIC_ENVIRONMENT}
    native, here = _run(_KERNELS, native_env).split(), _run(_KERNELS, dict(os.environ)).split()
    assert len(native) == len(here) == 6
    changed = [i for i, (a, b) in enumerate(zip(native, here)) if a != b]
    assert changed, "the other numeric environment computed every kernel as the native one: it tests nothing here"


@pytest.mark.skipif(not OTHER, reason="only in the other numeric environment of .ci/run")
def test_a_sample_replayed_in_the_other_environment_agrees_within_the_tolerance(tmp_path):
    """The controller's replay of a sample, natively and here: the same records, floats within
    the cross-platform tolerance (how many differ at all is printed)."""
    rec = read_recording(SAMPLES / "ellipse.mcap")
    here = replay(rec)
    out = tmp_path / "native.pkl"
    code = ("import pickle, sys; from tactile_cli.recording import read_recording; "
            "from tests.golden.test_samples import SAMPLES, replay; "
            "pickle.dump(replay(read_recording(SAMPLES / 'ellipse.mcap')), open(sys.argv[1], 'wb'))")
    env = {k: v for k, v in os.environ.items() if k not in NUMERIC_ENVIRONMENT}
    root = Path(__file__).resolve().parents[2]
    subprocess.run([sys.executable, "-c", code, str(out)], check=True, env=env, cwd=root)
    native = pickle.loads(out.read_bytes())
    assert len(native) == len(here)
    assert first_difference(native, here) is None, first_difference(native, here)
    print(f"{sum(not same_bits(a, b) for a, b in zip(native, here))} of {len(here)} records differ in their bits")
