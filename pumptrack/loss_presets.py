"""Documented values of the loss parameters (``--losses NAME``): rolling resistance and air drag.

The paper's model has no losses (``none``). The presets are for a rider standing upright on a
BMX or pump-track bike (20-26 inch knobby or semi-slick tyres at 2-3 bar):

- ``c_rr``: road tyres on smooth asphalt lie at about 0.003-0.008; the coefficient rises with
  tread, small wheels and rough or loose ground (Wilson and Schmidt, Bicycling Science, 4th ed.,
  MIT Press 2020, on rolling resistance; Macdermid, Fink and Stannard, J. Sports Sci.
  33(3):277-285, 2015, doi:10.1080/02640414.2014.942682, compare mountain-bike tyres on
  hard-pack by deceleration tests). Chosen, as assumptions at the upper end for knobby 20-26 inch
  tyres: 0.012 on asphalt, 0.025 on hard-packed dirt.
- ``CdA``: an upright rider's drag area is about 0.4-0.6 m^2 (Wilson and Schmidt, ch. 5;
  Debraux, Grappe, Manolova and Bertucci, Sports Biomech. 10(3):197-218, 2011); a pump-track
  rider stands up and moves: 0.5 m^2.
- ``rho``: dry air at 20 C and sea level, 1.2 kg/m^3.

- ``mu`` (the grip a surface gives, :data:`GRIP`): the peak friction coefficient of a rubber
  tyre on dry asphalt or concrete is about 0.8-1.0 (Pacejka, Tire and Vehicle Dynamics, 3rd ed.,
  Butterworth-Heinemann 2012, ch. 1; for bicycle tyres, Wilson and Schmidt, ch. 7, on braking:
  about 0.8 dry); on hard-packed dirt about 0.5-0.7 (loose over hard: lower). Chosen: 0.8 on
  asphalt, 0.6 on dirt, the lower ends for knobby tyres cornering, not braking straight.

These are a starting point: c_rr varies by a factor two with the tyre and its pressure.
A surface is a losses preset with its grip: the realistic model's default is ``asphalt``
unless a track's ``[defaults]`` names its ``surface`` (:mod:`pumptrack.model_defaults`).
"""

from __future__ import annotations

#: name -> the loss parameters it sets (the model's own names, layout.PARAM_NAMES).
PRESETS: dict[str, dict[str, float]] = {
    "none": {"c_rr": 0.0, "CdA": 0.0, "rho": 1.2},
    "asphalt": {"c_rr": 0.012, "CdA": 0.5, "rho": 1.2},
    "dirt": {"c_rr": 0.025, "CdA": 0.5, "rho": 1.2},
}


#: surface -> the friction coefficient mu its tyres have (the grip limit); "none" has no surface.
GRIP: dict[str, float] = {"asphalt": 0.8, "dirt": 0.6}
#: The surfaces (the presets with a grip).
SURFACES = tuple(GRIP)
#: The surface of a realistic run on a track whose [defaults] name none.
DEFAULT_SURFACE = "asphalt"


def preset(name: str) -> dict[str, float]:
    """The parameters of a preset; ValueError naming the choices for an unknown one."""
    if name not in PRESETS:
        raise ValueError(f"unknown losses preset {name!r} (choices: {', '.join(PRESETS)})")
    return dict(PRESETS[name])
