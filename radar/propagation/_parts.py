"""A kind of path as the propagation stages hand it over: a dict of :class:`radar.paths.PathSet` fields."""

from __future__ import annotations

import numpy as np

from radar.paths import PathSet


def _empty_parts():
    z = np.zeros(0)
    zi = np.zeros(0, dtype=np.int64)
    return dict(element=zi, delay_s=z, delay_rate=z, amplitude=z.astype(complex), direction=np.zeros((0, 3)),
                bounces=zi, target_class=zi, object_id=zi, point=np.zeros((0, 3)), is_los=np.zeros(0, bool))


def assemble(parts: list[dict], n_elements: int) -> PathSet:
    """The frame's PathSet: the kinds of path one after the other, in the order of ``parts``."""
    cat = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return PathSet(n_elements=n_elements, **cat)
