"""What several benchmarks share: a small process pool and their JSON output."""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor

#: the most worker processes a benchmark starts (the machines it is written for have 2 cores)
MAX_WORKERS = 2


def run_all(run_task, tasks, workers: int) -> list:
    """``run_task`` of every task, in order, in at most ``workers`` processes (1: in this one)."""
    workers = max(1, min(workers, MAX_WORKERS, os.cpu_count() or 1))
    if workers == 1:
        return [run_task(t) for t in tasks]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(run_task, tasks, chunksize=1))


def emit_json(text: str, save: str | None, show: bool) -> bool:
    """Write a JSON document to ``save`` (if given) and print it when ``show``; whether it was printed."""
    if save:
        with open(save, "w", encoding="utf-8") as f:
            f.write(text + "\n")
    if show:
        print(text)
    return show
