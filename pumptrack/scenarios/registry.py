"""The scenarios a command line can name with ``--scenario`` (solve and simulate read this)."""

from __future__ import annotations

from types import ModuleType

from pumptrack.scenarios import roller_benchmark

SCENARIOS: dict[str, ModuleType] = {roller_benchmark.NAME: roller_benchmark}
