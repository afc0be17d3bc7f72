"""The benchmark runs on tiny sizes and writes well-formed results (no time is asserted)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from pumptrack import native

REPO = Path(__file__).resolve().parents[1]
SECTIONS = ("machine", "plan", "ocp", "dynamics", "floor", "pipeline", "targets", "notes")
OCP_CONTENDERS = ("native", "native_lbfgs", "sx_vm", "mx_vm", "jit-O1")
#: stats whose median must be strictly positive (the others may be 0, e.g. no Hessian calls)
POSITIVE = ("setup_s", "solve_s", "nlp_eval_s", "ipopt_s", "iterations", "ns_per_point")

pytestmark = pytest.mark.skipif(native.library() is None, reason="needs the native library")


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder written by ``python -m pumptrack.bench --quick``."""
    folder = tmp_path_factory.mktemp("bench")
    subprocess.run(
        [sys.executable, "-m", "pumptrack.bench", "--quick", "--out", str(folder)],
        cwd=REPO,
        check=True,
        capture_output=True,
    )
    return folder


@pytest.fixture(scope="module")
def results(out: Path) -> dict:
    """The parsed results.json."""
    return json.loads((out / "results.json").read_text(encoding="utf-8"))


def stats(node: object, path: str = "") -> Iterator[tuple[str, dict]]:
    """Every {median, min, max, n} dict in the results, with where it is."""
    if isinstance(node, dict):
        if {"median", "min", "max", "n"} <= node.keys():
            yield path, node
            return
        for key, value in node.items():
            yield from stats(value, f"{path}/{key}")
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from stats(value, f"{path}/{i}")


def test_sections_and_contenders(results: dict) -> None:
    assert set(SECTIONS) <= results.keys()
    assert set(OCP_CONTENDERS) <= results["ocp"]["contenders"].keys()
    assert {"native", "numpy", "casadi_map"} <= results["dynamics"]["contenders"].keys()
    assert {"rhs", "rhs_jac"} <= results["floor"].keys()
    assert {"cffi_build", "solve_cold", "solve_warm", "derive"} <= results["pipeline"].keys()
    assert results["machine"]["cpu"] and results["machine"]["cores"] >= 1


def test_stats_are_finite_ordered_and_positive(results: dict) -> None:
    found = list(stats(results))
    assert len(found) > 30
    for path, s in found:
        values = (s["median"], s["min"], s["max"])
        assert all(math.isfinite(v) and v >= 0 for v in values), path
        assert s["min"] <= s["median"] <= s["max"], path
        assert s["n"] == results["plan"]["repeats"], path
        if path.rsplit("/", 1)[-1] in POSITIVE:
            assert s["median"] > 0, path


def test_ocp_contenders_agree(results: dict) -> None:
    for name, c in results["ocp"]["contenders"].items():
        assert c["success"] and c["same_objective"], name
        assert c["speedup"]["solve_s"] > 0, name
    assert results["ocp"]["contenders"]["jit-O1"]["compile_s"]["median"] > 0


def test_floor_and_targets(results: dict) -> None:
    for kernel in ("rhs", "rhs_jac"):
        f = results["floor"][kernel]
        assert f["ratio"] > 0 and f["arithmetic_ops"] > 0 and f["sin_cos_calls"] > 0
    assert len(results["targets"]) == 8
    assert {t["status"] for t in results["targets"]} <= {"met", "missed", "skipped"}


def test_markdown_holds_the_tables(out: Path, results: dict) -> None:
    text = (out / "results.md").read_text(encoding="utf-8")
    assert results["machine"]["cpu"] in text and "CasADi" in text
    rows = [line for line in text.splitlines() if line.startswith("|")]
    assert "| --- |" in text and len(rows) > 20
    assert all(line.endswith("|") for line in rows)
