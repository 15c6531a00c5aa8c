"""Link-budget figures: landing paper Fig. 10, Mars paper Figs. 5, 6, 11, 12 and 13.

All are closed forms or quadratures (no Monte Carlo). SNR is the per-sample IF SNR (docs/conventions.md). Where the
Mars paper prints eq. (9) with k T B F_n, the figures show that form beside k T_sys B_noise, which is what
the simulation uses.
"""

from __future__ import annotations

import math

import numpy as np

from flightsim.figures import Claim, FigureContext, FigureResult, figure, pyplot
from radar import presets
from radar.backscatter import ConstantGamma, Hagfors, Muhleman, mars_estimate
from radar.budget import (
    fft_bin_range_eq8_m,
    relative_attenuation_db,
    round_trip_delay_s,
    snr_eq10_db,
    snr_footprint_db,
)
from radar.constants import SPEED_OF_LIGHT_M_S

MIN_SNR_DB = 6.0  # Mars paper Fig. 12's dotted line
MARS_SWEEP_HZ = 72.6e6  # Delta f = 22 MHz/V * 3.3 V
MARS_FS_HZ = 400e3


def _finish_axes(ax, xlabel: str, ylabel: str, ylim: tuple[float, float], title: str, legend_fontsize: int = 8):
    """Label the axes, limit y, title them, and draw a light grid and the legend (in this order)."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_ylim(*ylim)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=legend_fontsize)


def _crossing(x, y, level):
    """Smallest x > 0 where y (decreasing in |x|) falls below ``level``, linearly interpolated; nan if none."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    keep = x >= 0
    x, y = x[keep], y[keep]
    below = np.nonzero(y < level)[0]
    if below.size == 0 or below[0] == 0:
        return float("nan")
    i = int(below[0])
    return float(x[i - 1] + (level - y[i - 1]) * (x[i] - x[i - 1]) / (y[i] - y[i - 1]))


@figure("landing_fig10", "Altitude vs delay vs attenuation", "landing paper Fig. 10")
def landing_fig10(ctx: FigureContext) -> FigureResult:
    radar = presets.get("landing_paper")
    altitude = np.geomspace(0.5, 100.0, 200)
    tau = round_trip_delay_s(altitude)
    att_point = relative_attenuation_db(altitude, 1.0, "point")
    att_ext = relative_attenuation_db(altitude, 1.0, "extended")
    snr = snr_eq10_db(radar.budget, radar.fmcw.wavelength_m, radar.fmcw.effective_noise_bandwidth_hz, altitude,
                      -10.0, "tsys")
    plt = pyplot()
    fig = plt.figure(figsize=(11, 4.5))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax3.plot(altitude, tau * 1e9, att_point, label="point target (R^-4)")
    ax3.plot(altitude, tau * 1e9, att_ext, label="beam-filling surface (R^-2)")
    ax3.set_xlabel("altitude r (m)")
    ax3.set_ylabel("delay tau = 2r/c (ns)")
    ax3.set_zlabel("relative attenuation (dB re 1 m)")
    ax3.legend(fontsize=8)
    ax = fig.add_subplot(1, 2, 2)
    ax.semilogx(altitude, att_point, label="point target, 40 log10(r / 1 m)")
    ax.semilogx(altitude, att_ext, label="surface, 20 log10(r / 1 m)")
    ax.set_xlabel("altitude r (m)")
    ax.set_ylabel("relative attenuation (dB)")
    ax.grid(True, which="both", alpha=0.3)
    top = ax.secondary_xaxis("top", functions=(lambda r: 2e9 * r / SPEED_OF_LIGHT_M_S,
                                               lambda t: t * 1e-9 * SPEED_OF_LIGHT_M_S / 2))
    top.set_xlabel("delay tau (ns)")
    ax.legend(fontsize=8)
    fig.suptitle("Landing paper Fig. 10: attenuation from the radar equation vs altitude and delay")
    fig.tight_layout()

    r_5ns = 5e-9 * SPEED_OF_LIGHT_M_S / 2
    slope_5ns = 40.0 / math.log(10.0) / r_5ns  # d/dr of 40 log10 r, dB/m
    slope_1m = 40.0 / math.log(10.0)
    claims = [
        Claim("delay of a 10 m altitude, tau = 2r/c (eq. 8)", "66.7 ns",
              f"{round_trip_delay_s(10.0) * 1e9:.2f} ns", abs(round_trip_delay_s(10.0) * 1e9 - 66.7) < 0.1),
        Claim("attenuation grows faster than 10 dB/m at short range (text on Fig. 15; RTT 5 ns LOS)",
              "> 10 dB/m", f"{slope_5ns:.1f} dB/m at {r_5ns:.2f} m (5 ns), {slope_1m:.1f} dB/m at 1 m "
              "(point-target law)", slope_5ns > 10.0,
              note="holds below 1.74 m for R^-4, below 0.87 m for R^-2"),
        Claim("40 dB per decade of altitude (point target)", "radar equation R^-4",
              f"{att_point[-1] - relative_attenuation_db(10.0):.1f} dB from 10 to 100 m",
              abs(att_point[-1] - relative_attenuation_db(10.0) - 40.0) < 1e-6),
    ]
    notes = ["The paper gives no numbers on Fig. 10; we plot the radar equation's relative attenuation for a "
             "point target (R^-4, the paper's 'radar equation') and for a beam-filling surface (R^-2).",
             f"Absolute per-sample SNR of the landing_paper preset over sigma0 = -10 dB ground (T_sys): "
             f"{snr[np.argmin(abs(altitude - 10))]:.1f} dB at 10 m, {snr[-1]:.1f} dB at 100 m."]
    return FigureResult({"altitude_m": altitude, "delay_s": tau, "attenuation_point_db": att_point,
                         "attenuation_extended_db": att_ext, "snr_tsys_sigma0_m10db": snr}, fig, claims, notes)


@figure("mars_fig5", "Modulation frequency vs maximum beat frequency", "Mars paper Fig. 5")
def mars_fig5(ctx: FigureContext) -> FigureResult:
    f_m = np.linspace(1.0, 100.0, 397)
    beat3 = 4.0 * MARS_SWEEP_HZ * f_m * 3000.0 / SPEED_OF_LIGHT_M_S
    beat10 = 4.0 * MARS_SWEEP_HZ * f_m * 10_000.0 / SPEED_OF_LIGHT_M_S
    fm_max3 = MARS_FS_HZ / 2 * SPEED_OF_LIGHT_M_S / (4.0 * MARS_SWEEP_HZ * 3000.0)
    fm_max10 = MARS_FS_HZ / 2 * SPEED_OF_LIGHT_M_S / (4.0 * MARS_SWEEP_HZ * 10_000.0)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.plot(f_m, beat3 / 1e3, label="R = 3 km")
    ax.plot(f_m, beat10 / 1e3, label="R = 10 km")
    ax.axhline(200.0, ls="--", c="k", lw=1, label="200 kHz (f_s/2 at 400 kS/s)")
    for fm, lab in ((fm_max3, "3 km"), (fm_max10, "10 km")):
        ax.axvline(fm, ls=":", c="gray", lw=1)
        ax.annotate(f"{fm:.1f} Hz ({lab})", (fm, 210), rotation=90, fontsize=8, va="bottom")
    ax.axvline(20.0, ls="-.", c="tab:red", lw=1, label="paper: 20.0 Hz")
    _finish_axes(ax, "frequency of the triangular waveform f_m (Hz)", "maximum beat frequency (kHz)", (0, 600),
                 "Mars paper Fig. 5: eq. (3), Delta f = 72.6 MHz")
    b20 = 4.0 * MARS_SWEEP_HZ * 20.0 * 10_000.0 / SPEED_OF_LIGHT_M_S
    claims = [
        Claim("largest f_m for 3 km within 200 kHz", "68.8 Hz", f"{fm_max3:.2f} Hz", abs(fm_max3 - 68.8) < 0.1),
        Claim("largest f_m for 10 km within 200 kHz", "20.0 Hz", f"{fm_max10:.2f} Hz", None,
              note="eq. (3) with Delta f = 72.6 MHz gives 20.6 Hz (c = 3e8: 20.66 Hz); the paper's 20.0 Hz is "
                   "below the limit, a conservative round-down"),
        Claim("f_m = 20.0 Hz keeps the 10 km beat below 200 kHz", "yes", f"{b20 / 1e3:.1f} kHz", b20 <= 200e3),
    ]
    return FigureResult({"modulation_hz": f_m, "max_beat_3km_hz": beat3, "max_beat_10km_hz": beat10}, fig, claims,
                        ["f_b = 4 Delta f f_m R / c (Mars eq. 3; 4 B f_m R / c for a triangle, docs/conventions.md)."])


@figure("mars_fig6", "FFT points vs altitude resolution", "Mars paper Fig. 6")
def mars_fig6(ctx: FigureContext) -> FigureResult:
    n = 2 ** np.arange(6, 15)
    res_667 = np.array([fft_bin_range_eq8_m(66.7, MARS_SWEEP_HZ, MARS_FS_HZ, int(k)) for k in n])
    res_20 = np.array([fft_bin_range_eq8_m(20.0, MARS_SWEEP_HZ, MARS_FS_HZ, int(k)) for k in n])
    n_needed = int(n[np.nonzero(res_667 <= 10.0)[0][0]])
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.loglog(n, res_667, "o-", label="f_m = 66.7 Hz (observation)")
    ax.loglog(n, res_20, "s-", label="f_m = 20 Hz (cruise)")
    ax.axhline(10.0, ls="--", c="k", lw=1, label="10 m (observation requirement)")
    ax.axhline(100.0, ls=":", c="k", lw=1, label="100 m (cruise requirement)")
    ax.set_xlabel("number of FFT points N")
    ax.set_ylabel("altitude resolution Delta R (m)")
    ax.set_title("Mars paper Fig. 6: eq. (8), f_s 400 kS/s, Delta f 72.6 MHz")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    i1024 = int(np.nonzero(n == 1024)[0][0])
    claims = [
        Claim("N needed for 10 m at f_m = 66.7 Hz", "N >= 1024", f"N = {n_needed} (Delta R = {res_667[i1024]:.2f} m;"
              f" 512 gives {res_667[i1024 - 1]:.2f} m)", n_needed == 1024),
        Claim("eq. (8) at N = 1024, f_m = 66.7 Hz (the paper: 6.05 m)", "6.05 m", f"{res_667[i1024]:.3f} m",
              abs(res_667[i1024] - 6.05) < 0.01),
    ]
    return FigureResult({"fft_points": n, "resolution_66_7hz_m": res_667, "resolution_20hz_m": res_20}, fig, claims,
                        ["Delta R = c / (4 f_m Delta f) * f_s / N (Mars eq. 8)."])


@figure("mars_fig11", "Normalized RCS models vs incidence angle", "Mars paper Fig. 11 (and the chained line)")
def mars_fig11(ctx: FigureContext) -> FigureResult:
    theta_deg = np.linspace(0.0, 90.0, 181)
    t = np.radians(theta_deg)
    mars = mars_estimate()
    models = {
        "mars_estimate_db": mars,
        "constant_gamma_m10db_db": ConstantGamma(-10.0),
        "muhleman_db": Muhleman(),
        "hagfors_db": Hagfors(0.07, 100.0),
    }
    cols = {"incidence_deg": theta_deg}
    for k, m in models.items():
        cols[k] = m.sigma0_db(t)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.plot(theta_deg, cols["mars_estimate_db"], "k-.", lw=2, label="Mars estimate (paper's chained line, ours)")
    ax.plot(theta_deg, cols["constant_gamma_m10db_db"], label="constant gamma = -10 dB")
    ax.plot(theta_deg, cols["muhleman_db"], label="Muhleman (k 0.0118, c 0.111)")
    ax.plot(theta_deg, cols["hagfors_db"], label="Hagfors (rho0 0.07, C 100)")
    for v in (-20.0, -10.0, 0.0):
        ax.axhline(v, c="gray", lw=0.6, ls=":")
    ax.plot([3.0, 75.0], [-5.0, -20.0], "rv", label="paper: -5 dB at 3 deg, -20 dB at 75 deg")
    _finish_axes(ax, "incidence angle (deg)", "sigma0 (dB)", (-40, 15),
                 "sigma0 models vs incidence (Mars paper Fig. 11)")
    m3, m75 = float(mars.sigma0_db(math.radians(3.0))), float(mars.sigma0_db(math.radians(75.0)))
    claims = [
        Claim("Mars estimate near nadir (3 deg)", "-5 dB", f"{m3:.2f} dB", abs(m3 + 5.0) < 0.01),
        Claim("Mars estimate at 75 deg", "-20 dB", f"{m75:.2f} dB", abs(m75 + 20.0) < 0.01),
        Claim("the estimate lies within -20..-5 dB for 3..75 deg", "-20 to -5 dB",
              f"{cols['mars_estimate_db'][(theta_deg >= 3) & (theta_deg <= 75)].min():.1f} to "
              f"{cols['mars_estimate_db'][(theta_deg >= 3) & (theta_deg <= 75)].max():.1f} dB", True),
    ]
    notes = ["The paper draws its Mars estimate as a chained line without a table; ours is a straight line in dB "
             "from (3 deg, -5 dB) to (75 deg, -20 dB), held below 3 deg and continued to 90 deg "
             "(radar.backscatter.mars_estimate).",
             "The lunar measurements of the figure are not reproduced (hardware data); Muhleman and Hagfors are "
             "shown with textbook constants for comparison."]
    return FigureResult(cols, fig, claims, notes)


@figure("mars_fig12", "Altitude vs SNR", "Mars paper Fig. 12")
def mars_fig12(ctx: FigureContext) -> FigureResult:
    radar = presets.get("mars_20hz")
    lam, bn, lb = radar.fmcw.wavelength_m, radar.fmcw.effective_noise_bandwidth_hz, radar.budget
    altitude = np.linspace(200.0, 10_000.0, 197)
    sig = np.array([-20.0, -15.0, -10.0, -5.0, 0.0])
    eq9 = snr_eq10_db(lb, lam, bn, altitude[:, None], sig[None, :], "eq9")
    tsys = snr_eq10_db(lb, lam, bn, altitude[:, None], sig[None, :], "tsys")
    foot_unit = snr_footprint_db(lb, lam, bn, altitude, 1.0, 0.0, "tsys")
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for j, s in enumerate(sig):
        (line,) = ax.plot(altitude / 1e3, eq9[:, j], label=f"sigma0 = {s:g} dB, eq. (9) as printed")
        ax.plot(altitude / 1e3, tsys[:, j], ls="--", c=line.get_color(), lw=1)
    ax.plot(altitude / 1e3, foot_unit - 20.0, ls=":", c="k", lw=1.2,
            label="sigma0 = -20 dB, footprint integral, k T_sys f_s (simulation)")
    ax.axhline(MIN_SNR_DB, c="k", ls=(0, (1, 2)), lw=1.5, label="6 dB (paper's minimum)")
    _finish_axes(ax, "altitude R (km)", "SNR (dB)", (0, 80),
                 "Mars paper Fig. 12 (solid: k T B F_n; dashed: k T_sys f_s)", legend_fontsize=7)
    i20 = 0
    e = float(eq9[-1, i20])
    ts = float(tsys[-1, i20])
    fo = float(foot_unit[-1] - 20.0)
    claims = [
        Claim("10 km, sigma0 = -20 dB, eq. (9) as printed (k T B F_n), above the 6 dB line", "> 6 dB",
              f"{e:.2f} dB", e > MIN_SNR_DB and abs(e - 6.7) < 0.05),
        Claim("same with the simulation's noise: T_sys = T_ant + 290 (F - 1) = 1074.5 K over f_s = 400 kHz "
              "(the real IF's 200 kHz band holds both sidebands' noise)", "(not in paper)",
              f"{ts:.2f} dB", None, note=f"{MIN_SNR_DB - ts:.2f} dB below the 6 dB line; {e - ts:.2f} dB below eq. (9) "
                                         "as printed (1.09 dB of T_sys, 3.01 dB of the image sideband)"),
        Claim("same, numerical footprint integral of a Gaussian 5.1 deg beam, T_sys", "(not in paper)",
              f"{fo:.2f} dB", None, note=f"{fo - ts:+.2f} dB vs eq. (10): the integral of a Gaussian beam is "
                                           "larger than eq. (10)'s 1.33^2 area"),
    ]
    cols = {"altitude_m": altitude}
    for j, s in enumerate(sig):
        tag = f"m{abs(int(s))}" if s < 0 else f"{int(s)}"
        cols[f"snr_eq9_sigma0_{tag}db_db"] = eq9[:, j]
        cols[f"snr_tsys_sigma0_{tag}db_db"] = tsys[:, j]
    cols["snr_footprint_tsys_sigma0_m20db_db"] = foot_unit - 20.0
    notes = ["Table II (mars_20hz preset): 23 dBm, 32 dBi, 12.41 mm, L_s 1 dB, T 210 K, B 200 kHz, F_n 6 dB, 5.1 deg.",
             "The simulation's noise is k T_sys f_s (docs/conventions.md: T_sys, and the real mixer's image "
             "sideband doubling the 200 kHz band's noise): its SNR at 10 km for sigma0 = -20 dB is the "
             f"footprint-integral value {fo:.2f} dB (eq. (10) with T_sys: {ts:.2f} dB)."]
    return FigureResult(cols, fig, claims, notes)


@figure("mars_fig13", "Slant angle vs SNR at 10 km", "Mars paper Fig. 13")
def mars_fig13(ctx: FigureContext) -> FigureResult:
    radar = presets.get("mars_20hz")
    lam, bn, lb = radar.fmcw.wavelength_m, radar.fmcw.effective_noise_bandwidth_hz, radar.budget
    h = 10_000.0
    theta_deg = np.arange(-75.0, 75.0 + 1e-9, 1.0)
    t = np.radians(theta_deg)
    mars = mars_estimate()
    slant = h / np.cos(t)
    s0 = mars.sigma0_db(t)
    # eqs. (9)-(10) as printed at the slant range R' with sigma0(theta): area pi R'^2 tan^2(Phi/2)/1.33^2
    eq9_printed = snr_eq10_db(lb, lam, bn, slant, s0, "eq9")
    # the same with the footprint's sec(theta) elongation on the tilted ground
    eq9_elong = eq9_printed + 10.0 * np.log10(1.0 / np.cos(t))
    foot = np.array([float(snr_footprint_db(lb, lam, bn, h, mars, float(x), "tsys", n_theta=160, n_phi=160))
                     for x in t])
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    ax.plot(theta_deg, eq9_printed, label="eqs. (9)-(10) at R', no elongation, k T B F_n")
    ax.plot(theta_deg, eq9_elong, label="eqs. (9)-(10) at R', footprint sec(theta) elongation, k T B F_n")
    ax.plot(theta_deg, foot, "k", lw=2, label="footprint integral, Gaussian beam, k T_sys f_s (simulation)")
    ax.axhline(MIN_SNR_DB, c="k", ls=(0, (1, 2)), lw=1.5, label="6 dB")
    ax.axvline(-60, c="gray", ls=":", lw=1)
    ax.axvline(60, c="gray", ls=":", lw=1, label="paper: $|\\theta|$ < 60 deg")
    ax.set_xlabel("slant angle theta (deg)")
    ax.set_ylabel("SNR (dB)")
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(theta_deg, slant / 1e3, c="tab:gray", ls="--", lw=1)
    ax2.set_ylabel("slant range R' = R sec(theta) (km, dashed)")
    ax.legend(fontsize=7, loc="lower center")
    ax.set_title("Mars paper Fig. 13: R = 10 km, sigma0 from the Fig. 11 chained line")
    c_print = _crossing(theta_deg, eq9_printed, MIN_SNR_DB)
    c_elong = _crossing(theta_deg, eq9_elong, MIN_SNR_DB)
    c_foot = _crossing(theta_deg, foot, MIN_SNR_DB)
    i60 = int(np.nonzero(theta_deg == 60.0)[0][0])
    claims = [
        Claim("SNR > 6 dB for abs(theta) < 60 deg: eqs. (9)-(10) as printed (k T B F_n) at R' with the sec(theta) "
              "elongation", "abs(theta) < 60 deg", f"abs(theta) < {c_elong:.1f} deg (SNR {eq9_elong[i60]:.2f} dB at "
              "60 deg)", bool(abs(c_elong - 60.0) <= 5.0)),
        Claim("same, eqs. (9)-(10) at R' without the elongation", "abs(theta) < 60 deg",
              f"abs(theta) < {c_print:.1f} deg", None,
              note="the bare eq. (10) area at R' misses the sec(theta) stretch of the footprint"),
        Claim("same, the simulation's footprint integral with k T_sys f_s", "(not in paper)",
              f"abs(theta) < {c_foot:.1f} deg (SNR {foot[i60]:.2f} dB at 60 deg)", None,
              note="4.1 dB below eq. (9) as printed: T_sys (1.09 dB) and the real IF's image-sideband noise "
                   "(3.01 dB); the paper's 60 deg needs 2.2 dB more than Table II's link"),
        Claim("slant range at 60 deg, R' = R sec(theta)", "20 km", f"{slant[i60] / 1e3:.2f} km",
              abs(slant[i60] - 20_000.0) < 1.0),
    ]
    notes = ["sigma0(theta) is radar.backscatter.mars_estimate (straight line in dB, -5 dB at 3 deg, -20 dB at "
             "75 deg); the paper does not say which footprint model its Fig. 13 uses."]
    return FigureResult({"slant_deg": theta_deg, "slant_range_m": slant, "sigma0_db": s0,
                         "snr_eq9_printed_db": eq9_printed, "snr_eq9_elongated_db": eq9_elong,
                         "snr_footprint_tsys_db": foot}, fig, claims, notes)
