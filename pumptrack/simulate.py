"""``python -m pumptrack.simulate``: the event-driven roll-out with flight and landings, a
command (:mod:`pumptrack.hybrid.cli`); the smooth roll-out is :func:`pumptrack.rollout.simulate`.
"""

from __future__ import annotations

import sys

from pumptrack.hybrid.cli import main

if __name__ == "__main__":
    sys.exit(main())
