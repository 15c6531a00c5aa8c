"""Mars dust storm attenuation (radar.dust) beside the negligible clear-air CO2 loss."""

import math

import numpy as np
import pytest

from radar.constants import SPEED_OF_LIGHT_M_S as C
from radar.dust import CLEAR_AIR_DB, KA_BAND_HZ, DustStorm
from radar.errors import ConfigError
from radar.paths import PathSet


def test_large_storm_at_ka_band_and_scaling():
    storm = DustStorm()
    # the JPL handbook's large storm: 3 dB at Ka-band through the dust column
    assert storm.zenith_db_at(KA_BAND_HZ) == pytest.approx(3.0, abs=1e-12)
    # Rayleigh absorption: proportional to frequency (the Mars presets' 24.15 GHz: 2.26 dB)
    assert storm.zenith_db_at(24.15e9) == pytest.approx(3.0 * 24.15 / 32.0, rel=1e-12, abs=0)
    assert CLEAR_AIR_DB == 0.0
    # from the top of the layer straight down and back: twice the zenith loss
    assert storm.path_loss_db(KA_BAND_HZ, 2 * storm.top_m) == pytest.approx(6.0, abs=1e-12)
    # an antenna at twice the top: only the half of the path below the top counts
    assert storm.path_loss_db(KA_BAND_HZ, 4 * storm.top_m, 2 * storm.top_m) == pytest.approx(6.0, abs=1e-12)
    with pytest.raises(ConfigError, match="dust_zenith_db"):
        DustStorm(zenith_db=-1.0)


def test_paths_lose_the_storms_two_way_loss():
    storm = DustStorm(zenith_db=3.0, top_m=10_000.0)
    h = 2000.0
    delays = np.array([2 * h / C, 2 * h / (C * math.cos(0.3))])
    paths = PathSet(n_elements=1, element=np.zeros(2, int), delay_s=delays, delay_rate=np.zeros(2),
                    amplitude=np.ones(2, complex), point=np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]]))
    out = storm.apply(paths, 24.15e9, np.array([0.0, 0.0, h]))
    loss_db = -20 * np.log10(np.abs(out.amplitude))
    alpha = 3.0 * (24.15 / 32.0) / 10_000.0
    assert loss_db == pytest.approx(alpha * C * delays, rel=1e-9, abs=0)
    assert loss_db[0] == pytest.approx(2 * alpha * h, rel=1e-9, abs=0)  # 0.91 dB at 2 km in a large storm
