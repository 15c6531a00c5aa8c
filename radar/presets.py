"""Named radars: the FM-CW waveform (:class:`radar.waveform.FMCWParams`) and the link budget
(:class:`radar.budget.LinkBudget`) of each radar the papers describe.

- ``landing_paper``: the landing paper's altimeter: 4.3 GHz, +/-100 MHz (B = 200 MHz), f_m 300 Hz
  (800 Hz per metre, after its eq. 14), real sampling at 1 MS/s (its Fig. 11). The paper gives a
  transmit power "from 10 dBm to 27 dBm" and a directivity "around 10 dBi": we choose 20 dBm and 10 dBi,
  a Gaussian beam whose directivity is 10 dBi (16 ln 2 / Phi^2: Phi = 60 deg), a 6 dB noise figure and a
  290 K antenna (the paper gives neither).
- ``mars_table2``: the Mars paper's Table II (23 dBm, 32 dBi, lambda 12.4 mm i.e. 24.15 GHz, L_s 1 dB,
  T 210 K, B 200 kHz, F_n 6 dB, Phi 5.1 deg) with Delta f = 72.6 MHz, f_m 66.7 Hz, f_s 400 kS/s real,
  N = 1024 samples per ramp: maximum range about 3.1 km (the 200 kHz Nyquist beat). The antenna
  temperature for T_sys is the printed T (210 K).
- ``mars_20hz``: Table II at f_m 20 Hz, designed to 10 km (Fig. 5: f_m <= 20.0 Hz for 10 km).
- ``mars_bench``: the bench of Tables III-V: RFbeam K-MC3 (19 dBm, 21 dBi, 24.15 GHz), Delta f = 200 MHz,
  f_m 1 kHz, f_s 400 kS/s, a 2.25 m-equivalent internal (cable) delay (the paper: 64 kHz expected at
  24 m, about 70 kHz measured), a 15 kHz high-pass, N = 1024 for eq. (8). A 0.5 ms ramp holds only 200
  samples at 400 kS/s, so N = 1024 spans consecutive ramps (or zero padding); the per-ramp bin is given
  beside it. The paper gives no beamwidth: 18 deg is Kraus's 41 253 / Phi^2 for 21 dBi (our choice).
  Noise figure 6 dB and 290 K are ours.
- ``itu_altimeter``: a generic 4.3 GHz FM-CW radio altimeter after the characteristics tabulated in
  Recommendation ITU-R M.2059: B = 150 MHz, 143 Hz triangle, 40 deg beam, 0.4 W (26.0 dBm), to
  1676 m (5500 ft). The gain is the Gaussian-beam directivity of a 40 deg beam (13.6 dBi); 1 MS/s real
  sampling (a 480 kHz beat at 1676 m), 6 dB noise figure and 290 K are ours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from radar.antenna import gaussian_beamwidth_from_gain, gaussian_gain_from_beamwidth
from radar.budget import LinkBudget
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.waveform import FMCWParams


@dataclass(frozen=True)
class RadarPreset:
    """A named radar: waveform, link budget, and what of it is ours rather than the paper's."""

    name: str
    description: str
    fmcw: FMCWParams
    budget: LinkBudget
    notes: tuple[str, ...] = ()

    @property
    def max_range_m(self) -> float:
        return self.fmcw.max_range_m if self.fmcw.max_range_m is not None else self.fmcw.max_unambiguous_range_m

    @property
    def installation_delay_s(self) -> float:
        return self.fmcw.installation_delay_s

    @property
    def highpass_hz(self) -> float | None:
        return self.budget.highpass_hz


def _landing_paper() -> RadarPreset:
    fmcw = FMCWParams(carrier_hz=4.3e9, sweep_bandwidth_hz=200e6, modulation_hz=300.0, sample_rate_hz=1e6)
    budget = LinkBudget(tx_power_dbm=20.0, tx_gain_dbi=10.0, rx_gain_dbi=10.0,
                        beamwidth_rad=gaussian_beamwidth_from_gain(10.0), feeder_loss_db=0.0,
                        noise_figure_db=6.0, temperature_k=290.0, antenna_temperature_k=290.0)
    return RadarPreset("landing_paper", "landing paper: 4.3 GHz, +/-100 MHz, f_m 300 Hz", fmcw, budget,
                       ("20 dBm chosen within the paper's 10-27 dBm; 10 dBi as printed; beam 60 deg from 10 dBi "
                        "(Gaussian); NF 6 dB, 290 K ours",))


def _table2(modulation_hz: float, max_range_m: float | None) -> tuple[FMCWParams, LinkBudget]:
    fmcw = FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=72.6e6, modulation_hz=modulation_hz,
                      sample_rate_hz=400e3, samples_per_ramp=1024, max_range_m=max_range_m)
    budget = LinkBudget(tx_power_dbm=23.0, tx_gain_dbi=32.0, rx_gain_dbi=32.0, beamwidth_rad=math.radians(5.1),
                        feeder_loss_db=1.0, noise_figure_db=6.0, temperature_k=210.0, antenna_temperature_k=210.0,
                        eq9_bandwidth_hz=200e3, fft_points=1024)
    return fmcw, budget


def _mars_table2() -> RadarPreset:
    fmcw, budget = _table2(66.7, None)
    return RadarPreset("mars_table2", "Mars paper Table II at f_m 66.7 Hz (observation), to about 3.1 km",
                       fmcw, budget, ("Table II as printed; T_ant = T = 210 K for T_sys",))


def _mars_20hz() -> RadarPreset:
    fmcw, budget = _table2(20.0, 10_000.0)
    return RadarPreset("mars_20hz", "Mars paper Table II at f_m 20 Hz (cruise), to 10 km", fmcw, budget,
                       ("Table II as printed; T_ant = T = 210 K for T_sys",))


def _mars_bench() -> RadarPreset:
    delay_s = 2.0 * 2.25 / SPEED_OF_LIGHT_M_S
    fmcw = FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=200e6, modulation_hz=1000.0, sample_rate_hz=400e3,
                      installation_delay_s=delay_s)
    beam = math.sqrt(41_253.0 / 10 ** 2.1)  # deg, Kraus for 21 dBi
    budget = LinkBudget(tx_power_dbm=19.0, tx_gain_dbi=21.0, rx_gain_dbi=21.0, beamwidth_rad=math.radians(beam),
                        feeder_loss_db=0.0, noise_figure_db=6.0, temperature_k=290.0, antenna_temperature_k=290.0,
                        highpass_hz=15e3, fft_points=1024)
    return RadarPreset("mars_bench", "Mars paper bench (Tables III-V): K-MC3, 200 MHz, f_m 1 kHz", fmcw, budget,
                       ("N = 1024 for eq. (8) spans consecutive 200-sample ramps", "beam 18 deg from 21 dBi (Kraus), "
                        "NF 6 dB, 290 K ours", "paper: eq. (8) printed as 0.09 m; measured spread 0.31 m"))


def _itu_altimeter() -> RadarPreset:
    fmcw = FMCWParams(carrier_hz=4.3e9, sweep_bandwidth_hz=150e6, modulation_hz=143.0, sample_rate_hz=1e6,
                      max_range_m=1676.0)
    beam = math.radians(40.0)
    gain_dbi = 10 * math.log10(gaussian_gain_from_beamwidth(beam))
    budget = LinkBudget(tx_power_dbm=10 * math.log10(400.0), tx_gain_dbi=gain_dbi, rx_gain_dbi=gain_dbi,
                        beamwidth_rad=beam, feeder_loss_db=0.0, noise_figure_db=6.0, temperature_k=290.0,
                        antenna_temperature_k=290.0)
    return RadarPreset("itu_altimeter", "ITU-R M.2059-style FM-CW radio altimeter: 4.3 GHz, 150 MHz, 143 Hz",
                       fmcw, budget, ("gain 13.6 dBi from the 40 deg beam (Gaussian); 1 MS/s, NF 6 dB, 290 K ours",))


_PRESETS = {
    "landing_paper": _landing_paper,
    "mars_table2": _mars_table2,
    "mars_20hz": _mars_20hz,
    "mars_bench": _mars_bench,
    "itu_altimeter": _itu_altimeter,
}


def names() -> list[str]:
    """The preset names, sorted."""
    return sorted(_PRESETS)


def get(name: str) -> RadarPreset:
    """The preset called ``name``; ConfigError naming the known ones otherwise."""
    try:
        factory = _PRESETS[name]
    except (KeyError, TypeError):
        raise ConfigError(f"preset: unknown radar {name!r}; known: {', '.join(names())}") from None
    return factory()
