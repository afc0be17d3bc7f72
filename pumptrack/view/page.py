"""ride.html: one self-contained page that shows a run in 3-D, offline.

The page carries plotly.js from the ``plotly`` package (only its bundled JavaScript is used;
the Python package is never imported), gzip-compressed and base64-encoded: 1.96 MB instead of
4.8 MB, unpacked by the browser's own DecompressionStream. The compressed bundle is cached per
user next to the native library (compressing takes 0.3 s, reading the cache 10 ms). The run
itself is a JSON block (positions to the millimetre, forces to the newton): about 0.1 MB.
"""

from __future__ import annotations

import base64
import gzip
import hashlib
import html
import importlib.util
import json
import os
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np

from pumptrack import native
from pumptrack.guide_colours import FEATURE_COLOURS, PHASE_COLOURS
from pumptrack.view.scene import Passed, Scene

#: The file every solve writes next to trajectory.csv.
FILE = "ride.html"


def plotly_js() -> Path:
    """plotly.min.js of the installed plotly package (found without importing plotly)."""
    spec = importlib.util.find_spec("plotly")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("ride.html needs the plotly package: pip install plotly")
    path = Path(next(iter(spec.submodule_search_locations))) / "package_data" / "plotly.min.js"
    if not path.is_file():
        raise RuntimeError(f"the plotly package has no {path.name} (expected {path})")
    return path


def packed_plotly() -> str:
    """plotly.min.js, gzip-compressed and base64-encoded; cached by the bundle's hash."""
    source = plotly_js().read_bytes()
    digest = hashlib.sha256(source).hexdigest()[:20]
    cached = native.cache_root() / "viewer" / f"plotly-{digest}.js.gz.b64"
    try:
        return cached.read_text(encoding="ascii")
    except OSError:
        pass
    packed = base64.b64encode(gzip.compress(source, 6, mtime=0)).decode("ascii")
    try:
        cached.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(
            "w", dir=cached.parent, delete=False, encoding="ascii"
        ) as tmp:
            tmp.write(packed)
        os.replace(tmp.name, cached)
    except OSError:
        pass  # an unwritable cache only costs the compression next time
    return packed


def _rounded(values: np.ndarray, decimals: int) -> list:
    return np.round(np.asarray(values, dtype=float), decimals).tolist()


def _passed(p: Passed) -> dict:
    """A feature where the run passes it: kind, label, metres along the line, lap, c(s) [m]."""
    return {"kind": p.kind, "label": p.label, "m": round(p.m, 2), "lap": p.lap,
            "at": _rounded(np.array(p.point), 3)}  # fmt: skip


def ride_data(sc: Scene, h: float) -> dict:
    """What the page's script reads: the scene as lists (positions in mm, forces in N)."""
    return {
        "track": sc.track,
        "coordinate": sc.coordinate,
        "unit": sc.unit,
        "h": h,
        "t": _rounded(sc.t, 4),
        "s": _rounded(sc.s, 4),
        "l": _rounded(sc.l, 4),
        "speed": _rounded(sc.speed, 3),
        "normal": _rounded(sc.normal, 0),
        "power": _rounded(sc.power, 0),
        "push": _rounded(sc.push, 0),
        "limits": list(sc.limits),
        "phase": list(sc.phase),
        "phaseColours": PHASE_COLOURS,
        "features": [_passed(p) for p in sc.features],
        "featureColours": FEATURE_COLOURS,
        "bike": _rounded(sc.bike.T, 3),
        "line": _rounded(sc.line.T, 3),
        "path": None if sc.path is None else _rounded(sc.path.T, 3),
        "rider": _rounded(sc.rider.T, 3),
        "arrow": _rounded(sc.arrow.reshape(sc.arrow.shape[0], 9), 3),
        "surface": dict(zip("xyz", (_rounded(c, 3) for c in sc.surface), strict=True)),
        "newtonPerMetre": sc.newton_per_metre,
        "zExaggeration": sc.z_exaggeration,
        "bounds": _rounded(sc.bounds, 3),
    }


def page(sc: Scene, h: float, heading: str) -> str:
    """The whole ride.html for a scene (h: the grid step [s], for playing in real time)."""
    folder = resources.files("pumptrack.view")
    template = folder.joinpath("ride.html").read_text(encoding="utf-8")
    data = json.dumps(ride_data(sc, h), separators=(",", ":")).replace("</", "<\\/")
    fills = {
        "{{TITLE}}": html.escape(f"pumptrack ride: {sc.track}"),
        "{{HEADING}}": html.escape(heading),
        "{{DATA}}": data,
        "{{PLOTLY}}": packed_plotly(),
        "{{SCRIPT}}": folder.joinpath("ride.js").read_text(encoding="utf-8"),
    }
    for key, value in fills.items():
        template = template.replace(key, value, 1)
    return template


def write(path: Path, sc: Scene, h: float, heading: str) -> Path:
    """Write ride.html; the path written."""
    path.write_text(page(sc, h, heading), encoding="utf-8")
    return path
