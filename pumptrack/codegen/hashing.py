"""The hash that names generated code: its sources' bytes and the SymPy version that printed it.

Kept apart from the emitters (which need SymPy) so that finding cached code does not import
SymPy, which takes 0.3 s.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from importlib.metadata import version
from pathlib import Path


def files_hash(paths: Iterable[Path], extra: str = "") -> str:
    """SHA-256 over files (by name and content, in the given order), SymPy's version and extra."""
    digest = hashlib.sha256(f"sympy {version('sympy')}\n{extra}\n".encode())
    for path in paths:
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()
