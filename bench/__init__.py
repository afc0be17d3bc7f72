"""Benchmarks of the native path against CasADi's own evaluators: ``python -m bench``.

One module per concept: ``plan`` and ``timing`` (sizes, alternated samples), ``ocp_contenders``,
``ocp_profile`` and ``ocp_solves`` (benchmark 1), ``dynamics_speed`` and ``floor`` (2 and 3),
``pipeline`` (4), ``tracks_bench`` (5, with ``previous``: the last run before the tracks
redesign), ``targets``, ``notes``, ``machine`` and ``markdown`` (the report); the CLI is
``__main__``, and ``paths`` finds the repository. A developer tool like derive/, not installed.
"""
