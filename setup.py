"""The build step pyproject.toml cannot state: the shipped scenario and sweep files stay in ``scenarios/`` at the
project's root, where users find them, and are copied into the built package as ``flightsim/data/scenarios``
so an installed package finds them through importlib.resources (flightsim.shipped)."""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent


class BuildPyWithScenarios(build_py):
    def run(self):
        super().run()
        src = ROOT / "scenarios"
        dst = Path(self.build_lib) / "flightsim" / "data" / "scenarios"
        for f in sorted(src.rglob("*.toml")):
            target = dst / f.relative_to(src)
            self.mkpath(str(target.parent))
            self.copy_file(str(f), str(target))


setup(cmdclass={"build_py": BuildPyWithScenarios})
