"""Samples of wall time: contenders alternated in rotating order, per point, per call, stats."""

from __future__ import annotations

import resource
import statistics
import time
from collections.abc import Callable

Stat = dict[str, float]
Run = Callable[[], dict[str, float]]


def stat(values: list[float]) -> Stat:
    """Median and range of repeated samples."""
    return {
        "median": statistics.median(values),
        "min": min(values),
        "max": max(values),
        "n": len(values),
    }


def alternate(contenders: dict[str, Run], repeats: int) -> dict[str, dict[str, list[float]]]:
    """Run every contender once per round, rotating the order; samples per contender and key."""
    names = list(contenders)
    samples: dict[str, dict[str, list[float]]] = {name: {} for name in names}
    for r in range(repeats):
        k = r % len(names)
        for name in names[k:] + names[:k]:
            for key, value in contenders[name]().items():
                samples[name].setdefault(key, []).append(float(value))
    return samples


def seconds(fn: Callable[[], object]) -> float:
    """Wall time of one call [s]."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def minor_faults() -> int:
    """Minor page faults of this process so far (first touches of fresh memory)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def per_point(fn: Callable[[], object], n: int) -> Run:
    """A sample of fn: nanoseconds per point, and the page faults it took."""

    def run() -> dict[str, float]:
        faults = minor_faults()
        ns = seconds(fn) / n * 1e9
        return {"ns_per_point": ns, "page_faults": minor_faults() - faults}

    return run


def per_call(fn: Callable[[], object], calls: int) -> Run:
    """A sample of ``calls`` calls of fn in microseconds per call."""

    def run() -> dict[str, float]:
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        return {"us_per_call": (time.perf_counter() - start) / calls * 1e6}

    return run
