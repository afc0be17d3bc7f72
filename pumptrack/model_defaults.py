"""Which model a run uses, realistic or ideal, and the option values that come with it.

The **realistic** model is the default for a rider's track: the ground only pushes (N >= 0 at
every RK4 stage; with ``--jumps`` the bike may fly instead), the grip is the surface's friction
coefficient, the losses are the surface's (``asphalt`` unless the track's ``[defaults]`` names
its ``surface``), and the rider is a human (:mod:`pumptrack.riders`, ``trained`` unless
``--rider`` or ``--rider-file``): the rider's reach and l'' bounds, peak link power and
force-velocity profile bound the pumping, and the rider's mass is the model's m_r.

The **ideal** model is the paper's: the ground may pull, no losses, no human limits. ``--ideal``
gives it on any track; a track whose ``[defaults]`` say ``model = "ideal"`` (the paper's) has it
unless a rider or a surface is asked for.

:func:`resolve` fills the options not given with the model's values and says where each came
from (``preset trained``, ``surface asphalt``, ``realistic model``, ``track file``, ``given``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pumptrack import loss_presets, riders
from pumptrack.tracks import Track
from pumptrack.tracks.spec import MODELS

REALISTIC, IDEAL = MODELS
#: The options that ask for the realistic model on a track that declares the ideal one.
ASKS_REALISTIC = ("rider", "rider_file", "surface")
#: The loss options a surface's preset stands for (given, the surface's losses are not used).
LOSS_KEYS = ("losses", "c_rr", "CdA", "rho")
#: option key -> the rider's attribute it takes in the realistic model.
RIDER_OPTIONS = {
    "l_bounds": "l_bounds",
    "u_bounds": "u_bounds",
    "max_power": "peak_power",
    "push_force": "push_force",
    "push_speed": "push_speed",
    "pull_force": "pull_force",
    "critical_power": "critical_power",
    "w_prime": "w_prime",
}

#: The options whose source summary.json's model names.
MODEL_KEYS = ("no_lift_off", "grip", *LOSS_KEYS, "m_r", *RIDER_OPTIONS, *ASKS_REALISTIC)


@dataclass(frozen=True)
class Model:
    """The model of a run: its name, surface and rider, and the source of every value."""

    name: str  #: REALISTIC or IDEAL
    surface: str | None
    rider: riders.Rider | None
    #: option key -> where its value came from ("given" for the command line and config files)
    sources: dict[str, str] = field(default_factory=dict)
    #: the values the model filled in (option keys)
    values: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """summary.json's ``model``: name, surface, rider and every value's source."""
        return {
            "name": self.name,
            "surface": self.surface,
            "rider": None if self.rider is None else self.rider.name,
            "sources": dict(sorted(self.sources.items())),
        }


def declared(track: Track) -> str:
    """The model a track's [defaults] declare (REALISTIC unless ``model = "ideal"``)."""
    return str(track.defaults_raw().get("model", REALISTIC))


def resolve(opts: dict[str, Any], track: Track) -> Model:
    """The model of these options on this track, with the values it fills in for the options
    not given (None or absent). RiderError or ValueError name a bad rider or surface."""
    given = {k for k, v in opts.items() if v is not None and v is not False}
    sources = {k: "given" for k in MODEL_KEYS if k in given}
    ideal = opts.get("ideal") or (
        declared(track) == IDEAL and not any(k in given for k in ASKS_REALISTIC)
    )
    if ideal:
        if any(k in given for k in ASKS_REALISTIC):
            named = ", ".join(f"--{k.replace('_', '-')}" for k in ASKS_REALISTIC if k in given)
            raise ValueError(f"--ideal has no rider and no surface: drop {named} or --ideal")
        return Model(IDEAL, None, None, sources)
    declared_surface = track.defaults_raw().get("surface")
    surface = opts.get("surface") or declared_surface or loss_presets.DEFAULT_SURFACE
    if surface not in loss_presets.GRIP:
        raise ValueError(
            f"unknown surface {surface!r} (surfaces: {', '.join(loss_presets.SURFACES)})"
        )
    where_surface = "given" if opts.get("surface") else (
        "track file" if declared_surface else "realistic model's default"
    )  # fmt: skip
    rider = riders.rider(opts.get("rider") or riders.DEFAULT, opts.get("rider_file"))
    if opts.get("m_r") is not None:
        rider = riders.for_mass(rider, float(opts["m_r"]))
    origin = f"rider {rider.name}"
    values: dict[str, Any] = {"no_lift_off": 0.0, "grip": loss_presets.GRIP[surface]}
    fill = {"no_lift_off": "realistic model: the ground only pushes",
            "grip": f"surface {surface} ({where_surface})"}  # fmt: skip
    if not any(k in given for k in LOSS_KEYS):
        values["losses"] = surface
        fill["losses"] = f"surface {surface} ({where_surface})"
    values["m_r"] = rider.mass
    fill["m_r"] = f"{origin}: {rider.sources.get('mass', 'preset')}"
    for key, attr in RIDER_OPTIONS.items():
        value = getattr(rider, attr)
        values[key] = tuple(value) if isinstance(value, tuple) else value
        fill[key] = f"{origin}: {rider.sources.get(attr, 'preset')}"
    filled = {k: v for k, v in values.items() if k not in given}
    sources |= {k: fill[k] for k in filled}
    return Model(REALISTIC, surface, rider, sources, filled)


def apply(opts: dict[str, Any], track: Track) -> tuple[dict[str, Any], Model]:
    """The options with the model's values filled in, and the model."""
    model = resolve(opts, track)
    return {**opts, **model.values}, model
