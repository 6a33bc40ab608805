"""Shared helpers for the benchmarks: repeated timing with medians."""

from __future__ import annotations

import os
import platform
import statistics
import time


def median_time(fn, repeat: int = 7, warmup: int = 1) -> float:
    """Median wall time of ``fn()`` over ``repeat`` runs [s] (after ``warmup`` runs)."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def machine_line() -> str:
    """One line describing the machine and the thread settings."""
    import numpy as np

    return (f"python {platform.python_version()}, numpy {np.__version__}, "
            f"{os.cpu_count()} cpus, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', '-')}")
