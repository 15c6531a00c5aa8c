"""A sweep's run list: the runs, their seeds and the random draws.

The run list is expanded deterministically: grid points in the order of the parameters (the first one
varies slowest), each crossed with ``samples`` random draws (one seeded generator per random parameter,
``SeedSequence([seed, 1], spawn_key=(parameter index,))``), each repeated ``repeats`` times. Run
``run_id = point_id * repeats + repeat`` gets the seed of ``numpy.random.SeedSequence(seed).spawn(...)``'s
child ``run_id`` (63 bits of its state), so the numbers of a run depend on (seed, run_id) only: adding
workers or resuming never changes them. A run's overrides are applied like ``--set field.path=value`` to
the study's ``base`` table, or handed to ``flightsim.load_scenario`` for task "scenario".
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np


def _kind(value: Any) -> str:
    """A sweep value's kind: "bool", "number" or "string" (the values of one axis are of one kind)."""
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int | float):
        return "number"
    return "string"


@dataclass(frozen=True)
class Run:
    """One run of a sweep: its identity, its seed and its overrides (field path -> value)."""

    run_id: int
    point_id: int
    repeat: int
    seed: int
    overrides: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"run_id": self.run_id, "point_id": self.point_id, "repeat": self.repeat, "seed": self.seed,
                "overrides": dict(self.overrides)}


def run_seed(base_seed: int, run_id: int) -> int:
    """The seed of run ``run_id``: child ``run_id`` of ``SeedSequence(base_seed).spawn``, as 63 bits."""
    child = np.random.SeedSequence(base_seed, spawn_key=(run_id,))
    return int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))


def _draw(dist: Any, samples: int, rng: np.random.Generator) -> list[Any]:
    """``samples`` values of a random axis's distribution (a flightsim.sweep.spec.Distribution: its ``kind``)."""
    if dist.kind == "uniform":
        return [float(v) for v in rng.uniform(dist.low, dist.high, samples)]
    if dist.kind == "normal":
        return [float(v) for v in rng.normal(dist.mean, dist.std, samples)]
    values = _normalize_values(dist.values)
    return [values[i] for i in rng.integers(0, len(values), samples)]


def _normalize_values(values: list[Any]) -> list[Any]:
    """Numbers of one axis share one type: all float when any is a float (one Parquet column type)."""
    if any(isinstance(v, float) for v in values) and all(_kind(v) == "number" for v in values):
        return [float(v) for v in values]
    return list(values)


def expand_runs(sweep: Any) -> list[Run]:
    """The runs of a loaded sweep (flightsim.sweep.spec.Sweep), in ``run_id`` order (the module docstring)."""
    spec = sweep.spec
    grid = [(p.field, _normalize_values(p.values)) for p in spec.parameter if p.values is not None]
    draws: dict[str, list[Any]] = {}
    for index, p in enumerate(spec.parameter):
        if p.distribution is not None:
            rng = np.random.default_rng(np.random.SeedSequence([spec.seed, 1], spawn_key=(index,)))
            draws[p.field] = _draw(p.distribution, spec.samples, rng)
    order = [p.field for p in spec.parameter]
    runs: list[Run] = []
    point = 0
    for combo in itertools.product(*(values for _, values in grid)):
        fixed = dict(zip((name for name, _ in grid), combo))
        for s in range(spec.samples or 1):
            merged = {**fixed, **{name: values[s] for name, values in draws.items()}}
            overrides = {name: merged[name] for name in order}
            for r in range(spec.repeats):
                run_id = point * spec.repeats + r
                runs.append(Run(run_id, point, r, run_seed(spec.seed, run_id), overrides))
            point += 1
    return runs
