"""A kind of path as the propagation stages hand it over: a dict of :class:`radar.paths.PathSet` fields."""

from __future__ import annotations

import numpy as np


def _empty_parts():
    z = np.zeros(0)
    zi = np.zeros(0, dtype=np.int64)
    return dict(element=zi, delay_s=z, delay_rate=z, amplitude=z.astype(complex), direction=np.zeros((0, 3)),
                bounces=zi, target_class=zi, object_id=zi, point=np.zeros((0, 3)), is_los=np.zeros(0, bool))
