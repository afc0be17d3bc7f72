"""The one home of every option of ``python -m pumptrack.solve``, ``python -m pumptrack.simulate``
and of a ``--config`` file (and a sweep file's ``[base]``): its name, type, unit, help, default,
the commands that take it and the range outside which a value is almost surely a unit slip.

Everything else is built from :data:`ALL`: solve's and simulate's argparse parsers and the
config schema with its checks and plausibility warnings (:mod:`pumptrack.cli_common`,
:mod:`pumptrack.config`), and the OcpSettings fields the options set (:data:`SETTINGS`).

- ``name``: the long option (``--l-bounds``); ``key``: where its value goes in the merged options
  and its key in a config file, the name with underscores unless stated (``--cda``: ``CdA``, the
  model's own name; ``--no-figures``: ``figures``, a config file taking ``no_figures`` too).
- ``kind``: :data:`NUMBER`, :data:`WHOLE`, :data:`NUMBERS` (``count`` of them; None: one or
  more), :data:`EXPRESSIONS` (as NUMBERS, each a number or an expression in the track's
  parameters and ``l_min``, ``l_mid``, ``l_max``: :mod:`pumptrack.tracks.start`),
  :data:`TEXT`, :data:`PATH` (text naming a file or folder), :data:`CHOICE` (one of
  ``choices``), :data:`FLAG` (given or not: the key becomes ``not default``; a config's
  true or false), :data:`TABLE` (``NAME=VALUE``, repeatable; a config's table of numbers).
- ``choices``: empty for a CHOICE whose choices are defined above this layer (the objectives,
  solvers and Hessian modes of :mod:`pumptrack.problem`, the animation formats of
  :mod:`pumptrack.view.animation`, the scenarios' registry); the application layer binds them
  with :func:`bind`.
- ``default``: the value when neither the command line, a config file nor a scenario gives one;
  None: resolved by the run (the track's [defaults], the problem, the model's Table I and the
  ``--losses`` preset, the default track).
- ``help``: the ``--help`` text with the unit in brackets; ``{name}`` fields are filled by the
  command from its own facts (the built-in tracks, the simulator's step).
- ``per_command``: what differs for a command (simulate's help, arity, group, required).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from pumptrack.layout import PARAM_NAMES
from pumptrack.loss_presets import PRESETS, SURFACES
from pumptrack.riders import preset_names

#: The rider presets (pumptrack/data/riders.toml).
RIDER_PRESETS = preset_names()

#: The commands (and files) that take options: solve, simulate, a config file, a sweep file's
#: [base] and axes; the sweep's run and plot command lines, the viewer, the figures' and the
#: report's redrawing.
SOLVE, SIMULATE, CONFIG, SWEEP = "solve", "simulate", "config", "sweep"
SWEEP_RUN, SWEEP_PLOT, VIEW, PLOTS, REPORT = "sweep run", "sweep plot", "view", "plots", "report"
#: A results folder's commands.
FOLDER = (VIEW, PLOTS, REPORT)
#: The kinds of value.
NUMBER, WHOLE, NUMBERS, TEXT, PATH = "number", "whole number", "numbers", "text", "path"
CHOICE, FLAG, TABLE, EXPRESSIONS = "choice", "flag", "table", "expressions"
KINDS = (NUMBER, WHOLE, NUMBERS, EXPRESSIONS, TEXT, PATH, CHOICE, FLAG, TABLE)

#: A setting of the problem: solve, its config file and a sweep's [base] and axes.
PROBLEM = (SOLVE, CONFIG, SWEEP)
#: Solve's and simulate's both.
EVERYWHERE = (SOLVE, SIMULATE, CONFIG, SWEEP)
#: About one run's output: not in a sweep.
RUN = (SOLVE, SIMULATE, CONFIG)


@dataclass(frozen=True)
class Range:
    """Values outside ``low..high`` are almost surely a unit slip (centimetres for metres, grams
    for kilograms): a run still goes ahead, with a warning saying ``why``."""

    low: float
    high: float
    why: str


@dataclass(frozen=True)
class Group:
    """An argument group of a command's parser: a titled section of --help, or (``exclusive``)
    options of which at most one may be given."""

    title: str | None
    exclusive: bool = False


#: Each command's argument groups, in --help's order; an option whose ``group`` its command does
#: not have is among the parser's own options.
GROUPS: dict[str, dict[str, Group]] = {
    SOLVE: {
        "track": Group("track"),
        "problem": Group("optimal control problem (default: the track's [defaults])"),
        "model": Group("model parameters (paper's Table I by default)"),
        "rider": Group("the rider and the ground (realistic by default but on the paper's track)"),
        "run": Group("running and output"),
    },
    SIMULATE: {"stop": Group(None, exclusive=True)},
}


@dataclass(frozen=True)
class Option:
    """One option (see the module's docstring for the fields)."""

    name: str
    kind: str
    help: str
    commands: tuple[str, ...] = PROBLEM
    unit: str | None = None
    count: int | None = None
    choices: tuple[str, ...] = ()
    default: Any = None
    #: the value of the option given without one (--no-lift-off: 0); None: a value is needed
    bare: Any = None
    metavar: str | tuple[str, ...] | None = None
    group: str | None = None
    required: bool = False
    key: str = ""
    #: an argument without a dash (``SWEEP.toml``, a results folder), named by its key
    positional: bool = False
    #: the OcpSettings field it sets (None: not a setting of the problem)
    setting: str | None = None
    plausible: Range | None = None
    per_command: Mapping[str, Mapping[str, Any]] = field(default_factory=dict, hash=False)

    def __post_init__(self) -> None:
        if not self.key:
            object.__setattr__(self, "key", self.name.replace("-", "_"))
        if self.kind not in KINDS:
            raise ValueError(f"option {self.name}: unknown kind {self.kind!r}")

    @property
    def config_keys(self) -> tuple[str, ...]:
        """Its keys in a config file: the key, and a flag's own name where that differs
        (``no_figures = true`` is ``figures = false``)."""
        own = self.name.replace("-", "_")
        return (self.key, own) if self.kind == FLAG and own != self.key else (self.key,)

    def of(self, command: str) -> Option:
        """The option as ``command`` takes it (its ``per_command`` differences applied)."""
        return replace(self, **self.per_command.get(command, {}))


def _model(name: str, help: str, unit: str, plausible: Range, **more: Any) -> Option:
    return Option(name, NUMBER, help, EVERYWHERE, unit, group="model", plausible=plausible, **more)


#: Every option, in solve's --help order (its groups: :data:`GROUPS`).
#:
#: :meta hide-value:
ALL: tuple[Option, ...] = (
    Option(
        "config",
        PATH,
        "TOML file with any of the options below "
        "(keys as the long options with underscores); the command line wins",
        (SOLVE,),
    ),
    # track
    Option(
        "scenario",
        CHOICE,
        "a published problem's settings (track, masses, g, x0, bounds, target, min-time); "
        "the command line wins",
        EVERYWHERE,
        group="track",
        per_command={SIMULATE: {"help": "a published problem's settings"}},
    ),
    Option(
        "track",
        TEXT,
        "a built-in track ({tracks}) or a track file (.toml); default: paper "
        "(python -m pumptrack.tracks list)",
        EVERYWHERE,
        metavar="NAME|FILE",
        group="track",
        per_command={SIMULATE: {"help": "built-in track or .toml (default: paper)"}},
    ),
    Option(
        "param",
        TABLE,
        "override a track parameter, in the track's units (repeatable), e.g. R=4",
        EVERYWHERE,
        metavar="NAME=VALUE",
        group="track",
        per_command={
            SIMULATE: {"help": "override a track parameter in the track's units (repeatable)"}
        },
    ),
    Option(
        "params",
        TABLE,
        f"the model parameters ({', '.join(PARAM_NAMES)}) as one table, as summary.json nests them",
        (CONFIG, SWEEP),
    ),
    # the optimal control problem
    Option(
        "objective",
        CHOICE,
        "distance: the paper's (furthest and fastest in T); min-time: the least T to "
        "--target; laps: the least T for --laps K laps (with the lap times); periodic: a steady "
        "lap (--power or --lap-time; needs losses and a closed track)",
        group="problem",
        setting="objective",
    ),
    Option(
        "power",
        NUMBER,
        "periodic: the fastest steady lap with mean positive link power <= P [W] "
        "(implies --objective periodic)",
        unit="W",
        metavar="P",
        group="problem",
        setting="power",
    ),
    Option(
        "lap-time",
        NUMBER,
        "periodic: the least rider work (mean positive link power) that holds a steady "
        "lap of T [s] (implies --objective periodic)",
        unit="s",
        metavar="T",
        group="problem",
        setting="lap_time",
    ),
    Option(
        "t-end",
        NUMBER,
        "stop at T [s] (default: the track's horizon T)",
        (SIMULATE,),
        unit="s",
        metavar="T",
        group="stop",
    ),
    Option(
        "target",
        NUMBER,
        "min-time: the s(T) to reach, in the track's coordinate (default: one lap from the "
        "start on a closed track, the end of an open one)",
        EVERYWHERE,
        group="problem",
        setting="target",
        per_command={
            SIMULATE: {
                "help": "stop when s reaches S (track coordinate); at most {t_max:g} s",
                "metavar": "S",
                "group": "stop",
            }
        },
    ),
    Option(
        "laps",
        WHOLE,
        "laps: the number of laps K (implies --objective laps)",
        metavar="K",
        group="problem",
        setting="laps",
    ),
    Option(
        "u-weight",
        NUMBER,
        "min-time, laps: w_u of the cost T + w_u int u^2 dt [s^4/m^2] (default: 0)",
        unit="s^4/m^2",
        group="problem",
        setting="u_weight",
    ),
    Option(
        "N",
        WHOLE,
        "min-time, laps: shooting intervals, h = T / N (default: 500; laps: 500 per lap)",
        group="problem",
        setting="intervals",
    ),
    Option(
        "T",
        NUMBER,
        "distance: horizon T [s] (paper: 5)",
        unit="s",
        group="problem",
        setting="T",
        plausible=Range(0.0, 600.0, "a pump-track run lasts seconds to minutes"),
    ),
    Option(
        "h",
        NUMBER,
        "distance: RK4 step and shooting interval h [s] (paper: 0.01)",
        EVERYWHERE,
        unit="s",
        group="problem",
        setting="h",
        per_command={SIMULATE: {"help": "RK4 step [s] (default {h_default:g})"}},
    ),
    Option(
        "l-bounds",
        NUMBERS,
        "bounds on the link length l [m] (paper: 0.27803 0.59559, from the measured data)",
        unit="m",
        count=2,
        metavar=("LO", "HI"),
        group="problem",
        setting="l_bounds",
        plausible=Range(0.05, 1.5, "a rider's centre of mass is 0.05-1.5 m from the bike"),
    ),
    Option(
        "u-bounds",
        NUMBERS,
        "bounds on the input u = l'' [m/s^2] (paper: -8.6648 30.1478)",
        unit="m/s^2",
        count=2,
        metavar=("LO", "HI"),
        group="problem",
        setting="u_bounds",
        plausible=Range(-200.0, 200.0, "a rider moves the body at most ~20 g"),
    ),
    Option(
        "q",
        NUMBERS,
        "linear state weights of the cost int q^T x + u^2 dt, x = (s, s', l, l') "
        "(paper: -65 -65 0 0)",
        count=4,
        metavar=("QS", "QDS", "QL", "QDL"),
        group="problem",
        setting="q",
    ),
    Option(
        "x0",
        EXPRESSIONS,
        "initial state: s, s' [1/s] in the track's coordinate (paper: phi [rad]), "
        "l [m], l' [m/s], each a number or an expression in the track's parameters and l_min, "
        "l_mid, l_max (paper: 0 pi/3 l_mid 0)",
        EVERYWHERE,
        count=4,
        metavar=("S", "DS", "L", "DL"),
        group="problem",
        setting="x0",
        per_command={
            SIMULATE: {
                "help": "start: s, s', l [m], l' [m/s] on the ground, or s, s', gap [m], "
                "gap' [m/s], l, l' in the air, each a number or an expression in the track's "
                "parameters and l_min, l_mid, l_max (default: the track's)",
                "count": None,
                "metavar": "X",
            }
        },
    ),
    Option(
        "v0",
        NUMBER,
        "start speed along the line [m/s]: s' = V / |c'(s0)| at the start's s0 whatever the "
        "track's coordinate; replaces the s' of --x0 (default: the track's)",
        EVERYWHERE,
        unit="m/s",
        metavar="V",
        group="problem",
        setting="v0",
        plausible=Range(0.5, 25.0, "pump-track riders go 2-15 m/s (km/h are 3.6 times more)"),
        per_command={
            SIMULATE: {
                "help": "start speed along the line [m/s]: replaces the s' of --x0 by "
                "V / |c'(s0)| (default: the track's)"
            }
        },
    ),
    Option(
        "u",
        PATH,
        "input u = l'' [m/s^2] from a CSV with columns t [s], u (held from each row on); "
        "default u = 0",
        (SIMULATE,),
        metavar="FILE.csv",
    ),
    Option(
        "jumps",
        FLAG,
        "min-time: let the bike fly where the ground would have to pull and land with a "
        "plastic impact (a multi-phase OCP; planar tracks; README, Jumps)",
        EVERYWHERE,
        default=False,
        group="problem",
        per_command={
            SIMULATE: {
                "help": "let the bike fly where the ground would have to pull (N < 0) and land "
                "with an impact; without it the bike is held on the line"
            }
        },
    ),
    Option(
        "e",
        NUMBER,
        "coefficient of restitution at landing, 0..1 (0)",
        (SIMULATE,),
    ),
    Option(
        "no-lift-off",
        NUMBER,
        "keep the normal force N >= N_MIN [N] at every RK4 stage (N_MIN default 0)",
        unit="N",
        bare=0.0,
        metavar="N_MIN",
        group="problem",
        setting="min_normal_force",
    ),
    Option(
        "grip",
        NUMBER,
        "limit the friction the line needs, sqrt(S^2 + T^2) <= MU N, at every RK4 stage",
        metavar="MU",
        group="problem",
        setting="grip",
    ),
    Option(
        "max-power",
        NUMBER,
        "limit the rider's link power P_link <= P [W] at every RK4 stage (elite BMX "
        "riders peak at about 1500 W)",
        unit="W",
        metavar="P",
        group="problem",
        setting="max_power",
    ),
    Option(
        "push-force",
        NUMBER,
        "the rider's push along the link at rest, F0 [N]: F_link <= F0 (1 - l'/v0) at every "
        "RK4 stage (realistic model: the rider's)",
        unit="N",
        metavar="F0",
        group="rider",
        setting="push_force",
        plausible=Range(100.0, 8000.0, "a rider pushes 0.5-6 times the body's weight"),
    ),
    Option(
        "push-speed",
        NUMBER,
        "the extension rate v0 [m/s] at which the rider's push vanishes (with --push-force)",
        unit="m/s",
        metavar="V0",
        group="rider",
        setting="push_speed",
        plausible=Range(0.5, 8.0, "squat-jump profiles have v0 of 2-4 m/s"),
    ),
    Option(
        "pull-force",
        NUMBER,
        "the hardest pull of the bike towards the body [N]: F_link >= -PULL at every RK4 "
        "stage (realistic model: the rider's)",
        unit="N",
        metavar="PULL",
        group="rider",
        setting="pull_force",
    ),
    Option(
        "critical-power",
        NUMBER,
        "the rider's critical power CP [W] (with --w-prime): above it the W' balance is spent, "
        "below it recovers (Skiba), held >= 0 as a state of the NLP (realistic model: the "
        "rider's)",
        unit="W",
        metavar="CP",
        group="rider",
        setting="critical_power",
        plausible=Range(50.0, 600.0, "cyclists' CP is 2-6 W/kg"),
    ),
    Option(
        "w-prime",
        NUMBER,
        "the rider's work capacity above CP, W' [J] (with --critical-power)",
        unit="J",
        metavar="J",
        group="rider",
        setting="w_prime",
        plausible=Range(2000.0, 60000.0, "cyclists' W' is 100-300 J/kg"),
    ),
    Option(
        "rider",
        CHOICE,
        "a human rider's reach, quickness and strength from a documented preset "
        "(pumptrack/data/riders.toml; default of the realistic model: trained)",
        choices=RIDER_PRESETS,
        group="rider",
    ),
    Option(
        "rider-file",
        PATH,
        "a measured rider: a TOML of the preset keys (mass, height, F0_per_kg, v0, ...) over "
        "its 'base' preset",
        metavar="FILE.toml",
        group="rider",
    ),
    Option(
        "surface",
        CHOICE,
        "the surface's losses and grip (default of the realistic model: the track's, else asphalt)",
        choices=SURFACES,
        group="rider",
    ),
    Option(
        "ideal",
        FLAG,
        "the ideal model on any track: the ground may pull, no losses, no human limits "
        "(the paper's track has it by default)",
        default=False,
        group="rider",
    ),
    Option(
        "line",
        CHOICE,
        "the line: fixed, the track file's path (default), or free, chosen across a surface "
        "track's line_strip by the optimisation (IPOPT)",
        group="problem",
        setting="line",
    ),
    Option(
        "solver",
        CHOICE,
        "ipopt (MUMPS) or fatrop (Riccati recursion over the stages); default: the "
        "faster for the objective (README, Solvers)",
        group="problem",
        setting="solver",
    ),
    Option(
        "hessian",
        CHOICE,
        "IPOPT Hessian (default: exact)",
        group="problem",
        setting="hessian",
    ),
    Option(
        "max-iter",
        WHOLE,
        "solver iteration limit (default: 3000)",
        group="problem",
        setting="max_iter",
    ),
    Option(
        "time-limit",
        NUMBER,
        "stop the solver after this many seconds of the run [s]: the files hold the last "
        "iterate with the status 'time limit', exit status 1 (default: none; Ctrl-C stops "
        "the same way, status 'interrupted', exit status 130)",
        (SOLVE, CONFIG),
        unit="s",
        group="run",
    ),
    # the model's parameters
    _model("m-b", "bike mass [kg] (15)", "kg", Range(3.0, 60.0, "bikes weigh 3-60 kg")),
    _model(
        "m-r",
        "rider mass [kg] (80)",
        "kg",
        Range(10.0, 200.0, "riders weigh 10-200 kg"),
        per_command={SIMULATE: {"help": "rider mass [kg] (80; the scenario's 75)"}},
    ),
    _model(
        "g-grav",
        "gravitational acceleration [m/s^2] (9.8067)",
        "m/s^2",
        Range(1.0, 30.0, "g is 9.81 m/s^2 on Earth"),
    ),
    Option(
        "losses",
        CHOICE,
        "rolling and air losses from a documented preset (default: none, the paper's); "
        "--c-rr, --cda and --rho override its values",
        EVERYWHERE,
        choices=tuple(PRESETS),
        group="model",
    ),
    _model(
        "c-rr",
        "rolling-resistance coefficient [-] (0)",
        "-",
        Range(0.0, 0.1, "bicycle tyres roll at c_rr 0.002-0.05"),
    ),
    _model(
        "cda",
        "drag area of rider and bike [m^2] (0)",
        "m^2",
        Range(0.0, 1.5, "a rider's drag area is 0.2-0.7 m^2"),
        key="CdA",
    ),
    _model(
        "rho",
        "air density [kg/m^3] (1.2)",
        "kg/m^3",
        Range(0.5, 1.5, "air is 0.7-1.3 kg/m^3 from 4000 m to sea level"),
    ),
    # running and output
    Option(
        "backend",
        CHOICE,
        "native C through CasADi externals, or CasADi SX of the generated "
        "Python (default: native; falls back to python without a C compiler)",
        EVERYWHERE,
        choices=("native", "python"),
        default="native",
        group="run",
        per_command={
            SIMULATE: {"help": "native C kernels or the generated Python (default: native)"}
        },
    ),
    Option(
        "out",
        PATH,
        "output folder (default: results)",
        (*RUN, SWEEP_RUN, SWEEP_PLOT),
        default="results",
        group="run",
        per_command={
            SIMULATE: {"help": "output folder", "required": True},
            SWEEP_RUN: {
                "help": "output folder: results.parquet, sweep.json, points/; a restart with "
                "the same folder runs only the missing points",
                "required": True,
                "metavar": "DIR",
                "default": None,
            },
            SWEEP_PLOT: {
                "kind": TEXT,
                "help": "file name without extension (default: DIR/plot_Y_by_X[_HUE])",
                "metavar": "STEM",
                "default": None,
            },
        },
    ),
    Option(
        "warm-start",
        PATH,
        "initial guess from a previous trajectory.csv or results folder; with its "
        "warm_start.json of the same problem, IPOPT restarts from its point and multipliers "
        "(default: the passive roll-out)",
        (*PROBLEM, SWEEP_RUN),
        metavar="FILE",
        group="run",
        per_command={
            SWEEP_RUN: {
                "kind": TEXT,
                "help": "start each point from its finished neighbour's solution along this "
                "[grid] axis (not T or h)",
                "metavar": "AXIS",
            }
        },
    ),
    Option(
        "quiet",
        FLAG,
        "no per-iteration progress",
        (*RUN, SWEEP_RUN, VIEW),
        default=False,
        group="run",
        per_command={
            SIMULATE: {"help": "no event lines while running"},
            SWEEP_RUN: {"help": "no progress bar"},
            VIEW: {"help": "no progress lines"},
        },
    ),
    Option(
        "no-figures",
        FLAG,
        "skip the figures and the report (ride.html is still written)",
        RUN,
        default=True,
        key="figures",
        group="run",
        per_command={SIMULATE: {"help": "skip the figure"}},
    ),
    Option(
        "svg",
        FLAG,
        "also write every figure as SVG",
        (*PROBLEM, PLOTS),
        default=False,
        group="run",
    ),
    Option(
        "animate",
        CHOICE,
        "also write the run in real time as ride.mp4 (default) or ride.gif",
        bare="mp4",
        group="run",
    ),
    # a sweep's run and plot, a results folder's commands
    Option(
        "sweep",
        PATH,
        "[base] settings (as solve --config), [grid] and/or [sample]",
        (SWEEP_RUN,),
        metavar="SWEEP.toml",
        positional=True,
    ),
    Option(
        "scheduler",
        TEXT,
        "a running Dask scheduler, e.g. tcp://127.0.0.1:8786 (default: a local cluster of "
        "worker processes, one thread each)",
        (SWEEP_RUN,),
        metavar="ADDRESS",
    ),
    Option(
        "workers",
        WHOLE,
        "local cluster: worker processes (default: one per core); with --scheduler: wait for "
        "N workers (default 1)",
        (SWEEP_RUN,),
        metavar="N",
    ),
    Option(
        "retry-failed",
        FLAG,
        "run the stored points that failed again (a restart otherwise runs only the missing "
        "ones); their new rows replace the old",
        (SWEEP_RUN,),
        default=False,
    ),
    Option(
        "keep-trajectories",
        FLAG,
        "write each point's trajectory.csv to DIR/trajectories/<id>.csv",
        (SWEEP_RUN,),
        default=False,
    ),
    Option("dir", PATH, "a sweep's output folder", (SWEEP_PLOT,), metavar="DIR", positional=True),
    Option("x", TEXT, "a varied setting", (SWEEP_PLOT,), metavar="SETTING", required=True),
    Option(
        "y",
        TEXT,
        "a number column of results.parquet, e.g. lap_time_reduction_percent",
        (SWEEP_PLOT,),
        metavar="QUANTITY",
        required=True,
    ),
    Option("hue", TEXT, "one line (or heat-map row) per value", (SWEEP_PLOT,), metavar="SETTING"),
    Option(
        "kind",
        CHOICE,
        "default: line",
        (SWEEP_PLOT,),
        choices=("line", "heatmap"),
        default="line",
    ),
    Option(
        "where",
        TABLE,
        "keep only the points with this value (repeatable)",
        (SWEEP_PLOT,),
        metavar="SETTING=VALUE",
        default=[],
    ),
    Option(
        "results",
        PATH,
        "folder with trajectory.csv and summary.json",
        FOLDER,
        positional=True,
        per_command={REPORT: {"help": "folder with summary.json (and the figures)"}},
    ),
)

#: The options that set an OcpSettings field: key -> the field (--N: ``intervals``,
#: --no-lift-off: ``min_normal_force``).
SETTINGS: dict[str, str] = {o.key: o.setting for o in ALL if o.setting is not None}


def bind(**choices: Sequence[str]) -> tuple[Option, ...]:
    """:data:`ALL` with the choices defined above this layer filled in (key = choices); a
    ValueError if a choice is left without choices or ``choices`` names another option."""
    empty = {o.key for o in ALL if o.kind == CHOICE and not o.choices}
    if set(choices) != empty:
        raise ValueError(f"bind the choices of exactly {sorted(empty)}, not {sorted(choices)}")
    return tuple(replace(o, choices=tuple(choices[o.key])) if o.key in empty else o for o in ALL)


def add_options(
    parser: argparse.ArgumentParser,
    command: str,
    facts: Mapping[str, Any] | None = None,
    defaults: bool = True,
    table: tuple[Option, ...] = ALL,
) -> None:
    """Every option of the table (default :data:`ALL`; the commands' with the choices bound,
    :data:`pumptrack.cli_common.OPTIONS`) that ``command`` takes, on ``parser``, in the table's
    order and in the command's groups (:data:`GROUPS`). ``facts`` fill the ``{name}`` fields of
    the help texts; ``defaults``: the table's defaults as the parser's (False: every default
    None, for a command that merges a config file after)."""
    holders: dict[str, Any] = {}
    for key, group in GROUPS.get(command, {}).items():
        holder: Any = parser.add_argument_group(group.title) if group.title else parser
        holders[key] = holder.add_mutually_exclusive_group() if group.exclusive else holder
    for option in table:
        if command in option.commands:
            opt = option.of(command)
            holder = holders.get(opt.group or "", parser)
            kw = _argument(opt, facts or {}, defaults)
            if opt.positional:  # named by its key, always given
                kw = {k: v for k, v in kw.items() if k not in ("dest", "default", "required")}
                holder.add_argument(opt.key, **kw)
            else:
                holder.add_argument(f"--{opt.name}", **kw)


def _argument(opt: Option, facts: Mapping[str, Any], defaults: bool) -> dict[str, Any]:
    """argparse's keywords for one option."""
    kw: dict[str, Any] = {"dest": opt.key, "help": opt.help.format_map(facts)}
    if opt.kind == FLAG:
        kw["action"] = "store_false" if opt.default else "store_true"
    elif opt.kind == TABLE:
        kw["action"] = "append"
    else:
        kw["type"] = {NUMBER: float, NUMBERS: float, WHOLE: int, EXPRESSIONS: str,
                      PATH: Path}.get(opt.kind)  # fmt: skip
    if opt.kind in (NUMBERS, EXPRESSIONS):
        kw["nargs"] = opt.count or "+"
    if opt.kind == CHOICE:
        kw["choices"] = opt.choices
    if opt.bare is not None:
        kw |= {"nargs": "?", "const": opt.bare}
    if opt.metavar is not None:
        kw["metavar"] = opt.metavar
    if opt.required:
        kw["required"] = True
    else:
        kw["default"] = opt.default if defaults else None
    return {k: v for k, v in kw.items() if v is not None or k == "default"}
