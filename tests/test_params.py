"""Params: Table I defaults and validation messages."""

from __future__ import annotations

import math

import pytest

from pumptrack import PARAM_NAMES, Params


def test_defaults_are_table_one() -> None:
    p = Params()
    table_one = {"m_b": 15.0, "m_r": 80.0, "g_grav": 9.8067, "R": 3.0, "r": 1.0, "lam": 3.0}
    assert p.as_dict() == table_one
    assert list(p.as_array()) == [p.as_dict()[n] for n in PARAM_NAMES]


@pytest.mark.parametrize("field", PARAM_NAMES)
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_bad_values_name_the_field(field: str, bad: float) -> None:
    with pytest.raises(ValueError, match=rf"parameter {field} must be positive and finite, got"):
        Params(**{field: bad})


def test_non_number_and_self_intersecting_torus() -> None:
    with pytest.raises(ValueError, match="m_b must be a number"):
        Params(m_b="15")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="tube radius r = 3.0 m must be smaller than R = 3.0 m"):
        Params(r=3.0)
