"""The claim experiment, timed: ``python -m benchmarks claim [--objects ...] [--seeds N] [--plant P] [--oracle]``.

Runs :func:`tactile_cli.experiment.claim.run_claim` (what ``tactile experiment claim``
runs) into a temporary folder (or ``--output``) with local worker processes, prints its
table and the wall time.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time


def main(argv=None) -> int:
    from tactile_cli.experiment.claim import DEFAULT_OBJECTS, Design, run_claim
    from tactile_cli.experiment.report import format_claim
    from tactile_cli.sweep import execute

    ap = argparse.ArgumentParser(prog="python -m benchmarks claim", description=__doc__.splitlines()[0])
    ap.add_argument("--objects", default=",".join(DEFAULT_OBJECTS))
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--plant", default="sdh2")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--oracle", action="store_true", help="also the oracle rows (tactile experiment claim --oracle)")
    ap.add_argument("--output", default=None, help="folder to keep (and resume) the recordings in")
    ap.add_argument("--save", default=None, metavar="FILE.json",
                    help="also write the rows, the command, the runs and the wall time as JSON (the docs read it)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="tactile-claim-") as tmp:
        out = args.output or tmp
        os.makedirs(out, exist_ok=True)
        t0 = time.perf_counter()
        runs = [0]

        def run(todo):
            runs[0] += len(todo)
            execute.execute(execute.plan(todo, out)[1], out, workers=args.workers)

        rows = run_claim(Design(tuple(args.objects.split(",")), args.seeds, args.plant, oracle=args.oracle), out, run)
        print(format_claim(rows))
        wall = time.perf_counter() - t0
        print(f"\n{runs[0]} runs on {args.workers} worker(s): {wall:.0f} s wall")
    if args.save:
        import json
        import sys

        from tactile_cli.files import AtomicFile

        data = {"command": "python -m benchmarks claim " + " ".join(sys.argv[1:] if argv is None else argv),
                "runs": runs[0], "wall_s": wall, "cores": args.workers, "rows": rows}
        with AtomicFile(args.save, force=True, text=True) as f:
            f.write(json.dumps(data, indent=1, default=str))
    return 0
