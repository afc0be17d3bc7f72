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


def native_available() -> bool:
    """True when the native library builds and loads here."""
    from pumptrack import native

    return native.library() is not None


#: For tests whose point is the native library (skipped on the Python fallback).
needs_native = pytest.mark.skipif(not native_available(), reason="native library unavailable")
