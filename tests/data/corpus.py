"""A corpus of realistic track files, drawn from the templates with a fixed seed.

``write_corpus(folder)`` writes :data:`FAMILIES`' tracks (32 by default) through the
templates' own API (:data:`pumptrack.tracks.templates.TEMPLATES`, as ``python -m
pumptrack.tracks new`` does, no subprocess): closed loops of two, three and four berms of
3-8 m radius banked 30-60 degrees with rollers 0.2-0.5 m high on their straights, and open
straights of the ``rollers`` template: level rollers, doubles (two big rollers) and
downhills. Every number is drawn by a NumPy Generator seeded with :data:`SEED`, within the
ranges below and clipped to what the templates accept (a roller's spacing at least what keeps
its faces under the templates' 40 degrees), then rounded to a builder's precision, so the
same seed writes the same bytes; a straight the template finds too long for its smoothing
loses its last rollers. ``python -m tests.data.corpus FOLDER`` writes it from the
command line.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pumptrack.tracks.templates import TEMPLATES, rollers, stadium
from pumptrack.tracks.templates.checks import TemplateError

#: The corpus' seed: the same seed, the same files.
SEED = 20261222
#: The berm radius [m], bank [degrees] and roller height [m] ranges of the issue.
RADIUS_M, BANK_DEG, HEIGHT_M = (3.0, 8.0), (30.0, 60.0), (0.2, 0.5)
#: A double's rollers: the top of the height range [m].
DOUBLE_HEIGHT_M = (0.4, 0.5)
#: Roller spacing, trough to trough [m] (its lower end raised by the face limit).
SPACING_M = (2.5, 4.5)
#: A berm's entry and exit transitions [m], and a straight's run beside its rollers [m].
TRANSITION_M, MARGIN_M = (1.5, 2.5), (1.0, 3.0)
#: The flat lead before and after a straight's rollers [m], and a downhill's grade [%].
LEAD_M, DOWNHILL_PERCENT = (1.5, 3.0), (-8.0, -3.0)
#: Rollers per loop straight, and per open straight (doubles have two).
LOOP_ROLLERS, STRAIGHT_ROLLERS = (1, 3), (3, 6)


@dataclass(frozen=True)
class CorpusTrack:
    """One track file of the corpus and the numbers it was drawn with."""

    name: str  #: the file's stem and the track's name, e.g. "loop3-02"
    path: Path  #: the .toml written (a loop's samples CSV beside it)
    family: str  #: a key of FAMILIES
    template: str  #: the template that wrote it (a key of TEMPLATES)
    closed: bool  #: a loop (laps and periodic apply)
    planar: bool  #: the line stays in a vertical plane (jumps apply)
    parameters: dict[str, float | int | str]  #: the template's arguments as drawn

    @property
    def berms(self) -> int:
        """The berms of a loop (0 on a straight)."""
        if self.template == stadium.NAME:
            return stadium.BERMS
        return int(self.parameters.get("berms", 0))

    @property
    def heights_m(self) -> list[float]:
        """The roller heights asked for [m], one per roller of one straight or loop straight."""
        if self.closed:
            return [float(self.parameters["roller_height"])] * int(self.parameters["rollers"])
        return [float(h) for h in str(self.parameters["heights"]).split(",")]


def _round(x: float, step: float) -> float:
    """x to a builder's precision (step), as a float with a short repr."""
    return float(f"{round(x / step) * step:.6g}")


def _spacing(rng: np.random.Generator, height: float) -> float:
    """A roller's spacing [m] in SPACING_M, at least what keeps its faces under the templates'
    MAX_ROLLER_SLOPE_DEG (rounded up to the cm)."""
    steepest = math.pi * height / math.tan(math.radians(rollers.MAX_ROLLER_SLOPE_DEG))
    low = max(SPACING_M[0], math.ceil(steepest * 100) / 100)
    return _round(rng.uniform(low, SPACING_M[1]), 0.01)


def _loop(berms: int) -> Callable[[np.random.Generator], dict[str, float | int | str]]:
    """A loop of ``berms`` berms: radius, bank, transition, rollers on straights that hold them."""

    def draw(rng: np.random.Generator) -> dict[str, float | int | str]:
        radius = _round(rng.uniform(*RADIUS_M), 0.01)
        bank = _round(rng.uniform(*BANK_DEG), 0.1)
        transition = _round(rng.uniform(*TRANSITION_M), 0.01)
        count = int(rng.integers(LOOP_ROLLERS[0], LOOP_ROLLERS[1] + 1))
        height = _round(rng.uniform(*HEIGHT_M), 0.01)
        spacing = _spacing(rng, height)
        straight = _round(count * spacing + rng.uniform(*MARGIN_M), 0.01)
        out: dict[str, float | int | str] = {"berms": berms} if berms != 2 else {}
        return {**out, "straight": straight, "radius": radius, "bank": bank,
                "transition": transition, "rollers": count, "roller_height": height,
                "roller_spacing": spacing}  # fmt: skip

    return draw


Draw = Callable[[np.random.Generator], dict[str, float | int | str]]


def _straight(heights: tuple[float, float], counts: tuple[int, int],
              grade: tuple[float, float]) -> Draw:  # fmt: skip
    """An open straight of ``rollers``: count, heights, spacings, lead and grade [%]."""

    def draw(rng: np.random.Generator) -> dict[str, float | int | str]:
        count = int(rng.integers(counts[0], counts[1] + 1))
        h = [_round(rng.uniform(*heights), 0.01) for _ in range(count)]
        d = [_spacing(rng, x) for x in h]
        return {"heights": ",".join(f"{x:g}" for x in h), "spacings": ",".join(f"{x:g}" for x in d),
                "lead": _round(rng.uniform(*LEAD_M), 0.01),
                "grade": _round(rng.uniform(*grade), 0.1)}  # fmt: skip

    return draw


@dataclass(frozen=True)
class Family:
    """A kind of track in the corpus: its template, how many, how its numbers are drawn."""

    template: str
    count: int
    draw: Callable[[np.random.Generator], dict[str, float | int | str]]
    closed: bool


#: The corpus' families, in the order written: 20 loops and 12 open straights.
FAMILIES: dict[str, Family] = {
    "stadium": Family("stadium", 7, _loop(2), True),
    "loop3": Family("loop", 7, _loop(3), True),
    "loop4": Family("loop", 6, _loop(4), True),
    "straight": Family("rollers", 5, _straight(HEIGHT_M, STRAIGHT_ROLLERS, (0.0, 0.0)), False),
    "doubles": Family("rollers", 4, _straight(DOUBLE_HEIGHT_M, (2, 2), (0.0, 0.0)), False),
    "downhill": Family("rollers", 3, _straight(HEIGHT_M, STRAIGHT_ROLLERS, DOWNHILL_PERCENT),
                       False),  # fmt: skip
}


def _flags(parameters: dict[str, float | int | str]) -> list[str]:
    return [x for k, v in parameters.items() for x in (f"--{k.replace('_', '-')}", str(v))]


def _write(template: str, parameters: dict[str, float | int | str], out: Path) -> None:
    """The template's file for these parameters, parsed as ``tracks new`` parses them."""
    p = argparse.ArgumentParser()
    TEMPLATES[template].arguments(p)
    args = p.parse_args(_flags(parameters))
    args.kind = template
    TEMPLATES[template].write(args, out)


def _fitting(parameters: dict[str, float | int | str]) -> dict[str, float | int | str]:
    """A straight's rollers, the last ones dropped until the template takes the straight's
    length (at most rollers.MAX_LENGTH_PER_WIDTH smoothing widths; the template's own check,
    on a scratch file)."""
    with tempfile.TemporaryDirectory() as tmp:
        while True:
            try:
                _write(rollers.NAME, parameters, Path(tmp) / "fit.toml")
                return parameters
            except TemplateError:
                heights, spacings = (str(parameters[k]).split(",") for k in ("heights", "spacings"))
                if len(heights) <= 2:  # no straight this short is refused: a drawing's bug
                    raise
                parameters = {**parameters, "heights": ",".join(heights[:-1]),
                              "spacings": ",".join(spacings[:-1])}  # fmt: skip


def corpus(folder: Path, seed: int = SEED) -> list[CorpusTrack]:
    """The corpus' tracks (names, paths in ``folder``, drawn parameters), without writing."""
    rng = np.random.default_rng(seed)
    out = []
    for family, f in FAMILIES.items():
        for i in range(f.count):
            name = f"{family}-{i + 1:02d}"
            drawn = f.draw(rng)
            drawn = _fitting(drawn) if f.template == rollers.NAME else drawn
            out.append(CorpusTrack(name, folder / f"{name}.toml", family, f.template, f.closed,
                                   not f.closed, drawn))  # fmt: skip
    return out


def write_corpus(folder: Path, seed: int = SEED) -> list[CorpusTrack]:
    """Write the corpus' track files into ``folder`` (created); its tracks."""
    folder.mkdir(parents=True, exist_ok=True)
    tracks = corpus(folder, seed)
    for t in tracks:
        _write(t.template, t.parameters, t.path)
    return tracks


def main(argv: list[str] | None = None) -> int:
    """``python -m tests.data.corpus FOLDER [--seed N]``: write the corpus, list its files."""
    p = argparse.ArgumentParser(prog="python -m tests.data.corpus", description=__doc__)
    p.add_argument("folder", type=Path, help="the folder to write the track files into")
    p.add_argument("--seed", type=int, default=SEED, help="the generator's seed")
    args = p.parse_args(argv)
    for t in write_corpus(args.folder, args.seed):
        print(f"{t.path}  {t.family}  {t.parameters}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
