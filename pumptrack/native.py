"""Build, cache and load the native library (cffi), or say why the Python fallback is used.

The library is cached per user in ``$PUMPTRACK_CACHE_DIR`` (default
``$XDG_CACHE_HOME/pumptrack`` or ``~/.cache/pumptrack``), in a folder named by a hash of the C
sources, headers, compile flags, compiler and Python ABI. A build goes to a private temporary
folder that is renamed into place in one step, so processes building at once never see a half
written library; a cached file whose SHA-256 does not match its record is rebuilt.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from types import ModuleType

from pumptrack.native_build import COMPILE_ARGS, MODULE_NAME
from pumptrack.sources import native_headers, native_sources

LIBRARY_NAME = MODULE_NAME + (sysconfig.get_config_var("EXT_SUFFIX") or ".so")
DIGEST_NAME = "sha256"


class NativeUnavailable(RuntimeError):
    """The native library cannot be built or loaded here (the message says why)."""


@dataclass(frozen=True)
class NativeLibrary:
    """The loaded library: ``lib`` holds the C functions, ``path`` is the shared object."""

    path: Path
    ffi: object
    lib: object
    build_seconds: float | None  #: time of the build in this process, None when cached


def cache_root() -> Path:
    """The per-user cache folder."""
    if os.environ.get("PUMPTRACK_CACHE_DIR"):
        return Path(os.environ["PUMPTRACK_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "pumptrack"


def compiler() -> list[str]:
    """The C compiler command setuptools will use (``$CC`` or Python's build compiler)."""
    cc = os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc"
    return shlex.split(cc)


def build_key() -> str:
    """Hash of everything the built library depends on."""
    digest = hashlib.sha256()
    for path in native_sources() + native_headers():
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    digest.update(repr((COMPILE_ARGS, compiler(), LIBRARY_NAME, sys.version_info[:2])).encode())
    return digest.hexdigest()[:24]


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _cached_library(folder: Path) -> Path | None:
    """The cached library if it is complete and matches its recorded digest, else None."""
    lib, record = folder / LIBRARY_NAME, folder / DIGEST_NAME
    try:
        if record.read_text().strip() == _file_digest(lib):
            return lib
    except OSError:
        pass
    return None


def _compile_into(tmp: Path) -> None:
    """Run the cffi build in a child process; raise with the compiler's output on failure."""
    proc = subprocess.run(
        [sys.executable, "-m", "pumptrack.native_build", str(tmp)],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        output = (proc.stdout + proc.stderr).strip()
        raise NativeUnavailable(f"the C build failed:\n{output}")
    built = Path(proc.stdout.strip().splitlines()[-1])
    shutil.move(str(built), tmp / LIBRARY_NAME)
    (tmp / DIGEST_NAME).write_text(_file_digest(tmp / LIBRARY_NAME) + "\n")


def ensure_built() -> tuple[Path, float | None]:
    """Path of a valid cached library, building it first if needed; and the build time."""
    folder = cache_root() / build_key()
    lib = _cached_library(folder)
    if lib is not None:
        return lib, None
    if folder.exists():  # present but corrupt or incomplete: discard it
        shutil.rmtree(folder, ignore_errors=True)
    cc = compiler()
    if shutil.which(cc[0]) is None:
        raise NativeUnavailable(f"no C compiler found (CC = {' '.join(cc)!r})")
    folder.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    tmp = Path(tempfile.mkdtemp(prefix="build-", dir=folder.parent))
    try:
        _compile_into(tmp)
        try:
            tmp.rename(folder)
        except OSError:  # another process published first; its library is as good as ours
            pass
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    lib = _cached_library(folder)
    if lib is None:
        raise NativeUnavailable(f"the built library in {folder} failed its integrity check")
    return lib, time.perf_counter() - start


def _import_extension(path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(MODULE_NAME, path)
    if spec is None or spec.loader is None:
        raise NativeUnavailable(f"cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load() -> NativeLibrary:
    """Build (if needed) and load the native library; raise :class:`NativeUnavailable`."""
    path, seconds = ensure_built()
    try:
        module = _import_extension(path)
    except ImportError as exc:
        raise NativeUnavailable(f"cannot load {path}: {exc}") from exc
    return NativeLibrary(path=path, ffi=module.ffi, lib=module.lib, build_seconds=seconds)


def forced_python() -> bool:
    """True when ``PUMPTRACK_BACKEND=python`` asks for the fallback."""
    return os.environ.get("PUMPTRACK_BACKEND", "").strip().lower() == "python"


@cache
def library() -> NativeLibrary | None:
    """The native library, or None (said once on stderr) when the fallback must be used."""
    if forced_python():
        print("pumptrack: PUMPTRACK_BACKEND=python, using the Python fallback", file=sys.stderr)
        return None
    try:
        return load()
    except NativeUnavailable as exc:
        print(
            f"pumptrack: native backend unavailable, using the Python fallback: {exc}",
            file=sys.stderr,
        )
        return None
