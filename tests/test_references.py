"""The project carries its own reference: code and docs cite docs/conventions.md and docs/architecture.md, never a
design file kept outside the repository or a tracker's issue number (the repository has to be read on its own)."""

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# spelled in two pieces so that this file does not match itself
OUTSIDE = re.compile("DESIGN" + r"\.md|issue [0-9]")


def _tracked_files() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, timeout=30, check=True)
    except (OSError, subprocess.SubprocessError):
        pytest.skip("not a git checkout")
    return [ROOT / name for name in out.stdout.splitlines()]


def test_nothing_cites_a_file_outside_the_repository_or_an_issue_number():
    hits = []
    for path in _tracked_files():
        if not path.is_file() or path.suffix not in {".py", ".md", ".toml", ".txt", ".cfg", ".xml", ""}:
            continue
        for i, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if OUTSIDE.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{i}: {line.strip()[:100]}")
    assert not hits, "references outside the repository:\n" + "\n".join(hits)


def test_the_references_it_cites_exist():
    for name in ("conventions.md", "architecture.md", "performance.md", "scenarios.md"):
        assert (ROOT / "docs" / name).is_file(), name
