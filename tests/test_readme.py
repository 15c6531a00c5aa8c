"""The README's Python example runs and prints what it says."""

import contextlib
import io
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_measures_10_m():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "README has no python example"
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(blocks[0], "README.md", "exec"), {})
    assert abs(float(out.getvalue().split()[-1]) - 10.0) < 0.01


def test_readme_gives_the_two_setup_commands():
    text = README.read_text()
    assert "pip install . && .venv/bin/flightsim run scenarios/earth_landing_urban.toml" in text
    assert "pip install '.[test]' && .venv/bin/python -m pytest" in text
