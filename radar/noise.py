"""Receiver noise: system temperature and noise power (docs/conventions.md).

T_sys = T_antenna + 290 K (F - 1), F the receiver noise factor (linear); noise power k T_sys B_noise over the noise
bandwidth (f_s for real and I/Q samples: a real mixer adds the image sideband's noise to its f_s/2 band). The Mars
paper's eq. (9) writes k T B F instead; :func:`noise_power_eq9_w` is that form, kept for reproducing the paper's
figure as printed.
"""

from __future__ import annotations

import numpy as np

from radar.constants import BOLTZMANN_J_K, REFERENCE_TEMPERATURE_K


def db_to_linear(db):
    return 10.0 ** (np.asarray(db, dtype=float) / 10.0)


def linear_to_db(x):
    return 10.0 * np.log10(np.asarray(x, dtype=float))


def system_temperature_k(antenna_temperature_k: float, noise_figure_db: float) -> float:
    """T_sys = T_ant + 290 (F - 1), K."""
    return antenna_temperature_k + REFERENCE_TEMPERATURE_K * (float(db_to_linear(noise_figure_db)) - 1.0)


def noise_power_w(system_temperature_k: float, noise_bandwidth_hz: float) -> float:
    """k T_sys B_noise, W."""
    return BOLTZMANN_J_K * system_temperature_k * noise_bandwidth_hz


def noise_power_eq9_w(temperature_k: float, bandwidth_hz: float, noise_figure_db: float) -> float:
    """k T B F_n as printed in the Mars paper's eq. (9), W."""
    return BOLTZMANN_J_K * temperature_k * bandwidth_hz * float(db_to_linear(noise_figure_db))
