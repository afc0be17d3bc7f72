"""See the ride: ride.html, an interactive 3-D viewer of a run, and an MP4 or GIF of it.

Every solve writes ride.html (:func:`write`); ``python -m pumptrack.view DIR`` (also
``pumptrack view DIR``) writes it from a results folder, with ``--mp4`` / ``--gif`` the
animation (:mod:`pumptrack.view.animation`) too. Both draw one :class:`~pumptrack.view.scene.Scene`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from pumptrack import derived
from pumptrack.tracks import Track
from pumptrack.tracks.surface_line import SurfaceLine
from pumptrack.trajectory import Trajectory
from pumptrack.view import page
from pumptrack.view.scene import Scene, build

__all__ = ["Scene", "build", "heading", "write"]


def heading(sc: Scene) -> str:
    """One line naming the run: track, horizon, distance and speed."""
    symbol = "φ" if sc.coordinate == "phi" else sc.coordinate
    return (
        f"pumptrack · track '{sc.track}' · T = {sc.t[-1]:g} s · {symbol}(T) = {sc.s[-1]:.3f} "
        f"{sc.unit} · speed {sc.speed[0]:.2f} → {sc.speed[-1]:.2f} m/s"
    )


def write(
    out: Path,
    traj: Trajectory,
    track: Track,
    optimum: derived.Derived,
    backend: str = "native",
    animations: Sequence[str] = (),
    say: Callable[[str], None] | None = None,
    limits: Sequence[dict] = (),
    line: SurfaceLine | None = None,
) -> list[str]:
    """Write ``out``/ride.html of a run (its trajectory on a uniform grid and its derived
    quantities) and ride.<fmt> for each of ``animations``; the names written. ``limits``:
    where the run's limits bind and are broken (:func:`pumptrack.rideable.marks`), marked on
    the line; ``line``: the free line the run rode, drawn over its strip beside the file's
    path."""
    sc = build(traj, track, optimum, backend, limits, line)
    page.write(out / page.FILE, sc, float(traj.t[1] - traj.t[0]), heading(sc))
    names = [page.FILE]
    if animations:
        # lazy: matplotlib and ffmpeg, only for an animation
        from pumptrack.view import animation

        for fmt in animations:
            if say is not None:
                say(f"pumptrack: writing ride.{fmt} ({animation.frame_times(sc).size} frames) ...")
            names.append(animation.write(out / f"ride.{fmt}", sc, say).name)
    return names
