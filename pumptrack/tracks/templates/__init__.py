"""Track files from a builder's numbers: ``python -m pumptrack.tracks new KIND --out FILE.toml``.

Each template is a module with ``NAME``, ``HELP``, ``arguments(parser)`` (its parameters, in m
and degrees, with a club track's defaults) and ``write(args, out)`` (the files written, the same
bytes for the same arguments; a refused parameter raises
:class:`~pumptrack.tracks.templates.checks.TemplateError`).
"""

from __future__ import annotations

from types import ModuleType

from pumptrack.tracks.templates import loop, rollers, stadium

TEMPLATES: dict[str, ModuleType] = {m.NAME: m for m in (stadium, loop, rollers)}
