"""The colours of the pumping guide, one home for guide.png and ride.html.

Each phase of the rider's link (:func:`pumptrack.guide.phases`) and each kind of track feature
(:data:`pumptrack.tracks.features.KINDS`) has one colour, written as ``#rrggbb`` so that both
matplotlib and a browser read it.
"""

from __future__ import annotations

#: The link shortening (compress), lengthening (extend) or held.
PHASE_COLOURS = {"compress": "#2166ac", "extend": "#d6604d", "hold": "#8c8c8c"}
#: Rollers' crests and troughs in grey, a berm's entry, apex and exit in green, a jump's
#: lift-off and landing (pumptrack.guide.JUMP_KINDS) in red.
FEATURE_COLOURS = {
    "crest": "#737373", "trough": "#737373", "berm entry": "#1b9e77", "apex": "#1b9e77",
    "berm exit": "#1b9e77", "lift-off": "#b2182b", "landing": "#b2182b",
}  # fmt: skip
