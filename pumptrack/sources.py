"""Where the C sources and the generated code live, and the generated Python kernels.

pumptrack is used from its repository (``pip install -e .``): ``csrc/`` and ``generated/`` sit
next to the package and are read from there.
"""

from __future__ import annotations

import importlib.util
from functools import cache
from pathlib import Path
from types import ModuleType

REPO = Path(__file__).resolve().parents[1]
CSRC = REPO / "csrc"
GENERATED = REPO / "generated"
GENERATED_MODULE = GENERATED / "pumptrack_model.py"


@cache
def generated_module() -> ModuleType:
    """The generated Python kernels (``name(z, p, ns) -> list``)."""
    if not GENERATED_MODULE.is_file():
        raise FileNotFoundError(
            f"{GENERATED_MODULE} is missing: run 'make derive' in the repository"
        )
    spec = importlib.util.spec_from_file_location("pumptrack_model", GENERATED_MODULE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def native_sources() -> list[Path]:
    """The C files compiled into the native library, in a fixed order."""
    return sorted(CSRC.glob("*.c")) + sorted(GENERATED.glob("*.c"))


def native_headers() -> list[Path]:
    """The headers the native library depends on, in a fixed order."""
    return sorted(CSRC.glob("*.h")) + sorted(GENERATED.glob("*.h"))
