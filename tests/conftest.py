"""Shared fixtures: the symbolic derivation is done once per test session."""

from __future__ import annotations

import pytest

from derive.kernels import Kernel, build_kernels
from derive.model import EquationsOfMotion, derive


@pytest.fixture(scope="session")
def eom() -> EquationsOfMotion:
    """The paper's model, derived symbolically."""
    return derive()


@pytest.fixture(scope="session")
def kernels(eom: EquationsOfMotion) -> list[Kernel]:
    """The emitted kernels, before CSE."""
    return build_kernels(eom)
