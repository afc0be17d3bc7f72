"""pumptrack: a bicycle on a pump track, from the Euler-Lagrange derivation to optimal pumping.

Implements Golembiewski et al., "The Dynamics of a Bicycle on a Pump Track -- First Results on
Modeling and Optimal Control".
"""

from pumptrack.params import PARAM_NAMES, Params

__all__ = ["PARAM_NAMES", "Params"]
__version__ = "0.1.0"
