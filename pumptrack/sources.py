"""Where the C sources, the generated code and the built-in tracks live; loading generated Python.

Everything a run needs ships inside the package, so an installed pumptrack (``pip install .``, a
wheel) works as a checkout does: the hand-written C in ``pumptrack/csrc/``, the generated C,
headers and Python in ``pumptrack/generated/`` (written by ``make derive``) and the built-in tracks
are package data. The SymPy generator ``derive/`` is a repository-only tool beside the package:
only :func:`generator_sources` (the input hash of ``make derive``, and the test that the generated
code is fresh) reads it, nothing at run time does.
"""

from __future__ import annotations

import importlib.util
import re
from functools import cache
from pathlib import Path
from types import ModuleType

PACKAGE = Path(__file__).resolve().parent
#: the checkout around the package (derive/, bench/, examples/, docs/); for an installed package
#: this is site-packages, which holds none of them (:func:`in_checkout`)
REPO = PACKAGE.parent
CSRC = PACKAGE / "csrc"
GENERATED = PACKAGE / "generated"
GENERATED_MODULE = GENERATED / "pumptrack_model.py"
BUILTIN_TRACKS = PACKAGE / "tracks" / "builtin"
DERIVE = REPO / "derive"
#: the generator's modules in derive/ that the generated code depends on, in hash order
DERIVE_SOURCES = (
    "emit.py", "kernels.py", "losses.py", "mechanics.py",
    "flight.py", "hybrid_emit.py", "hybrid_kernels.py", "impact.py",
)  # fmt: skip


def in_checkout() -> bool:
    """True when the package is used from its repository (a git checkout with derive/)."""
    return (REPO / ".git").exists() and DERIVE.is_dir()


def load_module(path: Path, name: str) -> ModuleType:
    """Import a generated Python file by path."""
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: run 'make derive' in the repository")
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@cache
def generated_module() -> ModuleType:
    """The generated generic kernels (``name(z, jet, p, ns) -> list``)."""
    return load_module(GENERATED_MODULE, "pumptrack_model")


def native_sources() -> list[Path]:
    """The C files compiled into the native library, in a fixed order."""
    return sorted(CSRC.glob("*.c")) + sorted(GENERATED.glob("*.c"))


def native_headers() -> list[Path]:
    """The headers the native library depends on, in a fixed order."""
    return sorted(CSRC.glob("*.h")) + sorted(GENERATED.glob("*.h"))


def packaged_generator_sources() -> list[Path]:
    """The generator's sources that ship in the package, in a fixed order."""
    files = sorted((PACKAGE / "codegen").glob("*.py"))
    files += [PACKAGE / "integrator.py", PACKAGE / "layout.py"]
    files += [
        PACKAGE / "tracks" / n for n in ("expressions.py", "jets.py", "spec.py", "symbolic.py")
    ]
    return files


def generator_sources() -> list[Path]:
    """Every file the generated code depends on, in a fixed order (for its input hash).

    Repository only: derive/ does not ship in the package.
    """
    if not DERIVE.is_dir():
        raise FileNotFoundError(f"{DERIVE} is missing: the generator lives in the repository only")
    files = [DERIVE / n for n in DERIVE_SOURCES] + packaged_generator_sources()
    return files + sorted(BUILTIN_TRACKS.glob("*.toml"))


@cache
def generated_input_hash() -> str:
    """The input hash ``make derive`` recorded in the banner of the generated model."""
    head = GENERATED_MODULE.read_text(encoding="utf-8")[:1000]
    match = re.search(r"^# Input hash \([^)]*\): ([0-9a-f]{64})$", head, re.MULTILINE)
    if match is None:
        raise ValueError(f"{GENERATED_MODULE} records no input hash: run 'make derive'")
    return match.group(1)
