"""The sizes and repeats of a benchmark run: the paper's, or tiny ones for the test."""

from __future__ import annotations

from dataclasses import dataclass

from pumptrack.problem import OcpSettings

#: built-in tracks whose OCP (their file's [defaults]) benchmark 5 solves besides the paper's
OTHER_TRACKS = ("rollers", "oval")
#: the built-in track copied to a user file (renamed) for the first-use and cached timings
USER_TRACK = "oval"


@dataclass(frozen=True)
class Plan:
    """Sizes and repeats of one benchmark run."""

    quick: bool
    repeats: int
    settings: OcpSettings  #: the OCP of benchmark 1 (and the track of benchmarks 2 and 3)
    points: int  #: points of benchmark 2
    single_calls: int  #: calls per sample of the one-point timing
    jit_flags: tuple[str, ...]  #: gcc optimisation flags of the JIT contenders
    probe_T: float | None  #: horizon [s] of the expanded-SX JIT probe, None: skipped
    solve_args: tuple[str, ...]  #: extra arguments of the end-to-end solve
    derive: bool  #: whether to time python -m derive
    track_T: float | None  #: horizon [s] of the other tracks' OCPs, None: their defaults
    reference: bool  #: whether the paper's OCP is the full one (compared with the previous run)


def plan_for(quick: bool, repeats: int | None) -> Plan:
    """The full run (the paper's sizes) or the quick one (tiny sizes, one repeat)."""
    if quick:
        return Plan(
            quick=True,
            repeats=repeats or 1,
            settings=OcpSettings(T=0.2),
            points=10**3,
            single_calls=200,
            jit_flags=("-O1",),
            probe_T=None,
            solve_args=("--T", "0.2"),
            derive=False,
            track_T=0.2,
            reference=False,
        )
    return Plan(
        quick=False,
        repeats=repeats or 7,
        settings=OcpSettings(),
        points=10**6,
        single_calls=20_000,
        jit_flags=("-O1", "-O2"),
        probe_T=0.05,
        solve_args=(),
        derive=True,
        track_T=None,
        reference=True,
    )
