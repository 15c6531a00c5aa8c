"""docs/reliability.md names the test of every case: each test it names exists, and the fault tests of
tests/flightsim/test_run_faults.py are all in it."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "reliability.md"


def _named_tests() -> list[tuple[str, str]]:
    """(file, test) of every `tests/...py::name` and of each `::name` after it in the same table cell."""
    named = []
    for cell in DOC.read_text().split("|"):
        current = None
        for path, name in re.findall(r"`(tests/[\w/]+\.py)?::(\w+)", cell):
            current = path or current
            assert current, f"{name}: no file before it in its cell"
            named.append((current, name))
    return named


def _defined(path: str) -> set[str]:
    tree = ast.parse((ROOT / path).read_text())
    return {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name.startswith("test_")}


def test_every_test_the_document_names_exists():
    named = _named_tests()
    assert len(named) > 40
    missing = [f"{p}::{n}" for p, n in named if n not in _defined(p)]
    assert not missing, missing


def test_every_fault_test_is_in_the_document():
    named = {n for p, n in _named_tests() if p == "tests/flightsim/test_run_faults.py"}
    assert _defined("tests/flightsim/test_run_faults.py") <= named
