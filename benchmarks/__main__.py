"""Run one benchmark: ``python -m benchmarks NAME [args]``.

Each benchmark is a module exposing ``main(argv: list[str]) -> int``; add new ones to
:data:`BENCHMARKS`.
"""

from __future__ import annotations

import importlib
import sys

BENCHMARKS = {
    "fit": "benchmarks.fit",
    "curvature": "benchmarks.curvature",
    "sim": "benchmarks.sim",
    "offline": "benchmarks.offline",
    "claim": "benchmarks.claim",
    "sweep": "benchmarks.sweep",
    "reliability": "benchmarks.reliability",
    "converge": "benchmarks.converge",
    "mechanism": "benchmarks.mechanism",
}


def main(argv: list[str] | None = None) -> int:
    """Dispatch ``argv[0]`` to its benchmark module with the remaining arguments."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        text = "usage: python -m benchmarks NAME [args]\n\nbenchmarks: " + ", ".join(sorted(BENCHMARKS))
        print(text, file=sys.stdout if argv else sys.stderr)  # asked for: stdout; a usage error: stderr
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in BENCHMARKS:
        print(f"unknown benchmark {name!r}; choose from: {', '.join(sorted(BENCHMARKS))}",
              file=sys.stderr)
        return 2
    return importlib.import_module(BENCHMARKS[name]).main(rest)


if __name__ == "__main__":
    sys.exit(main())
