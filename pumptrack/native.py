"""Build, cache and load the native library (cffi), or say why the Python fallback is used.

The library is cached per user in ``$PUMPTRACK_CACHE_DIR`` (default
``$XDG_CACHE_HOME/pumptrack`` or ``~/.cache/pumptrack``), in a folder named by a hash of the C
sources, headers, compile flags, compiler and Python ABI. A user's closed-form track's generated
jet is compiled alone into a module of its own (:class:`Extra`), cached the same way: a new
track costs one small compile, not the library's again. A build goes to
a private temporary folder that is renamed into place in one step, so processes building at
once never see a half written library; a cached file whose SHA-256 does not match its record is
rebuilt.
"""

from __future__ import annotations

import ctypes
import hashlib
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import Any

from pumptrack.native_build import COMPILE_ARGS, EXT_SUFFIX, MODULE_NAME, compiler
from pumptrack.sources import native_headers, native_sources

DIGEST_NAME = "sha256"


@dataclass(frozen=True)
class Extra:
    """The C sources of a module beside the library (a user track's jet): (C file, header
    with its prototypes) pairs."""

    name: str  #: a C identifier that names the extension module
    files: tuple[tuple[Path, Path], ...]

    def paths(self) -> list[Path]:
        """Every file, in order."""
        return [p for pair in self.files for p in pair]


class NativeUnavailable(RuntimeError):
    """The native library cannot be built or loaded here (the message says why)."""


@dataclass(frozen=True)
class NativeLibrary:
    """The loaded library: ``lib`` holds the C functions, ``path`` is the shared object."""

    path: Path
    #: the built module's cffi.FFI and lib: their C functions exist only at run time (Any)
    ffi: Any
    lib: Any
    build_seconds: float | None  #: time of the build in this process, None when cached


def cache_root() -> Path:
    """The per-user cache folder."""
    if os.environ.get("PUMPTRACK_CACHE_DIR"):
        return Path(os.environ["PUMPTRACK_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "pumptrack"


def _module_name(extra: Extra | None) -> str:
    return MODULE_NAME if extra is None else f"{MODULE_NAME}_{extra.name}"


def _library_name(extra: Extra | None) -> str:
    return _module_name(extra) + EXT_SUFFIX


def build_key(extra: Extra | None = None) -> str:
    """Hash of everything the built library depends on."""
    digest = hashlib.sha256()
    for path in native_sources() + native_headers() + (extra.paths() if extra else []):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    key = (COMPILE_ARGS, compiler(), _library_name(extra), sys.version_info[:2])
    digest.update(repr(key).encode())
    return digest.hexdigest()[:24]


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _cached_library(folder: Path, name: str) -> Path | None:
    """The cached library if it is complete and matches its recorded digest, else None."""
    lib, record = folder / name, folder / DIGEST_NAME
    try:
        if record.read_text().strip() == _file_digest(lib):
            return lib
    except OSError:
        pass
    return None


def _compile_into(tmp: Path, extra: Extra | None) -> None:
    """Run the cffi build in a child process; raise with the compiler's output on failure."""
    files = [str(p) for p in extra.paths()] if extra else []
    proc = subprocess.run(
        [sys.executable, "-m", "pumptrack.native_build", str(tmp), _module_name(extra), *files],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        output = (proc.stdout + proc.stderr).strip()
        raise NativeUnavailable(f"the C build failed:\n{output}")
    built = Path(proc.stdout.strip().splitlines()[-1])
    name = _library_name(extra)
    shutil.move(str(built), tmp / name)
    (tmp / DIGEST_NAME).write_text(_file_digest(tmp / name) + "\n")


def publish(folder: Path, build: Callable[[Path], None]) -> None:
    """Build into a fresh folder beside ``folder`` and rename it into place whole, so that
    concurrent first uses never see half a build; where another process published first, its
    build stands (as good as ours)."""
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="build-", dir=folder.parent))
    try:
        build(tmp)
        try:
            tmp.rename(folder)
        except OSError:  # another process published first
            pass
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def ensure_built(extra: Extra | None = None) -> tuple[Path, float | None]:
    """Path of a valid cached library, building it first if needed; and the build time."""
    folder = cache_root() / build_key(extra)
    name = _library_name(extra)
    lib = _cached_library(folder, name)
    if lib is not None:
        return lib, None
    if folder.exists():  # present but corrupt or incomplete: discard it
        shutil.rmtree(folder, ignore_errors=True)
    cc = compiler()
    if shutil.which(cc[0]) is None:
        raise NativeUnavailable(f"no C compiler found (CC = {' '.join(cc)!r})")
    start = time.perf_counter()
    publish(folder, lambda tmp: _compile_into(tmp, extra))
    lib = _cached_library(folder, name)
    if lib is None:
        raise NativeUnavailable(f"the built library in {folder} failed its integrity check")
    return lib, time.perf_counter() - start


def _import_extension(path: Path, name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise NativeUnavailable(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load(extra: Extra | None = None) -> NativeLibrary:
    """Build (if needed) and load the native library; raise :class:`NativeUnavailable`."""
    path, seconds = ensure_built(extra)
    try:
        module = _import_extension(path, _module_name(extra))
    except ImportError as exc:
        raise NativeUnavailable(f"cannot load {path}: {exc}") from exc
    return NativeLibrary(path=path, ffi=module.ffi, lib=module.lib, build_seconds=seconds)


def forced_python() -> bool:
    """True when ``PUMPTRACK_BACKEND=python`` asks for the fallback."""
    return os.environ.get("PUMPTRACK_BACKEND", "").strip().lower() == "python"


def library(extra: Extra | None = None) -> NativeLibrary | None:
    """The native library (or an extra module beside it), or None (said once on stderr) for
    the fallback."""
    return _library(extra)


@cache
def _library(extra: Extra | None) -> NativeLibrary | None:
    """:func:`library`, cached on the one positional form (library() and library(None) agree)."""
    if forced_python():
        if extra is None:
            print("pumptrack: PUMPTRACK_BACKEND=python, using the Python fallback", file=sys.stderr)
        return None
    if extra is not None:  # a track's jet module calls into the library: load that first,
        base = library()  # in the global scope, where the jet's references resolve
        if base is None:
            return None
        ctypes.CDLL(str(base.path), mode=os.RTLD_NOW | os.RTLD_GLOBAL)
    try:
        return load(extra)
    except NativeUnavailable as exc:
        print(
            f"pumptrack: native backend unavailable, using the Python fallback: {exc}",
            file=sys.stderr,
        )
        return None
