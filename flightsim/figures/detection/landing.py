"""The landing paper's detection figures (Ferreira Júnior et al., 4.3 GHz altimeter), reproduced.

The altimeter: 4.3 GHz, B = 200 MHz, f_m = 300 Hz triangle, 800 Hz/m. Figs. 5-9 (frequency vs altitude, FFT
and level crossing, time windows), 11 (relative error vs SNR), 13-15 (multipath). 100 runs per point (the
paper's count), real sampling at 1 MS/s, noise white up to f_s/2 (the real samples' band, so the IF bandwidth
is 500 kHz); the trials are :mod:`flightsim.figures.detection.common`'s. The axes are per-sample SNR, which
for one link is the same for real and I/Q samples (the real mixer's f_s/2 band holds the image sideband's
noise too, docs/conventions.md): equal SNR on the axis is equal echo power and noise density for both.
"""

from __future__ import annotations

import math

import numpy as np

from flightsim.figures import Claim, FigureContext, FigureResult, figure, pyplot
from flightsim.figures.detection.common import C, add_noise, crossing_snr_db, mean_ci, trials_real, unit_iq, wilson_ci
from radar.detection import beat_spectrum, estimate_beats, level_crossing_beats, spectrum_peaks
from radar.waveform import FMCWParams

#: Comparator hysteresis of the level-crossing detector, in noise standard deviations (per channel).
HYSTERESIS_SIGMA = 2.0
TIME_WINDOWS = (0.1, 0.25, 0.5, 1.0, 2.0)  # fractions of T (the paper's "wavelengths")
FIG11_IF_HZ = 100e3  # the band-limited IF of Fig. 11's sensitivity case


def landing_params(time_window: float | None = 0.5, sampling: str = "real") -> FMCWParams:
    """The landing paper's altimeter: 4.3 GHz, +/-100 MHz, f_m 300 Hz triangle, 1 MS/s (max range 100 m)."""
    return FMCWParams(carrier_hz=4.3e9, sweep_bandwidth_hz=200e6, modulation_hz=300.0, sample_rate_hz=1e6,
                      shape="triangle", sampling=sampling, time_window=time_window, max_range_m=100.0)


def eq14_beat_hz(range_m):
    """Landing paper eq. (14): f = 8 Delta_f f_m r / c, Delta_f = 100 MHz, f_m = 300 Hz."""
    return 8 * 100e6 * 300.0 * np.asarray(range_m, dtype=float) / C


def window_samples_of(params: FMCWParams, z: np.ndarray, time_window: float) -> np.ndarray:
    """(..., n) the first ``time_window`` T of consecutive ramps (blanked samples dropped) of z (..., ramps, N)."""
    n = int(round(time_window * params.period_s * params.sample_rate_hz))
    flat = z.reshape(*z.shape[:-2], -1)
    if n > flat.shape[-1]:
        raise ValueError(f"time_window: {time_window} T needs {n} samples, {flat.shape[-1]} synthesized")
    return flat[..., :n]


def crb_ratios(snr_db, trials: int, rng: np.random.Generator, n: int = 1024) -> dict:
    """RMSE / sqrt(CRB_real) of the ML and three-bin refinements per SNR: real tones of random frequency
    (>= 10 bins from DC and Nyquist) and phase, N = 1024 (the accuracy bar: RMSE <= 1.2 sqrt(CRB_real))."""
    from radar.detection import crb_real_tone_hz2

    out = {}
    t = np.arange(n)
    for s_db in snr_db:
        snr = 10 ** (s_db / 10)
        k = rng.uniform(10, n / 2 - 10, trials)
        ph = rng.uniform(0, 2 * np.pi, trials)
        x = np.sqrt(2 * snr) * np.cos(2 * np.pi * k[:, None] * t / n + ph[:, None]) + rng.standard_normal((trials, n))
        crb = crb_real_tone_hz2(snr, n, 1.0)
        out[s_db] = {r: float(np.sqrt(np.mean((estimate_beats(x, 1.0, refine=r) - k / n) ** 2) / crb))
                     for r in ("ml", "three_bin")}
    return out


# --------------------------------------------------------------------------------------------------------
# Landing paper Fig. 5: frequency vs altitude, eq. (14) vs FFT
# --------------------------------------------------------------------------------------------------------


@figure("landing_fig5", "Beat frequency vs altitude: eq. (14) and the FFT detector (staircase)",
        "landing paper Fig. 5")
def landing_fig5(ctx: FigureContext) -> FigureResult:
    rng = ctx.rng
    trials = ctx.trials_or(100)
    p = landing_params(0.5)
    alt = np.arange(0.5, 30.0 + 1e-9, 0.25)
    snr_db = 20.0
    z = unit_iq(p, alt)[:, 0, :]
    f_bin = np.empty((alt.size, trials))
    f_ml = np.empty((alt.size, trials))
    for i in range(0, alt.size, 16):
        sl = slice(i, i + 16)
        x = add_noise(trials_real(z[sl], rng.uniform(0, 2 * np.pi, (z[sl].shape[0], trials))), 10 ** (snr_db / 10), rng)
        f_bin[sl] = estimate_beats(x, p.sample_rate_hz, refine="none")
        f_ml[sl] = estimate_beats(x, p.sample_rate_hz, refine="ml")
    f14 = eq14_beat_hz(alt)
    fb, fb_lo, fb_hi = mean_ci(f_bin)
    fm, fm_lo, fm_hi = mean_ci(f_ml)
    noise_free_bin = estimate_beats(np.sqrt(2) * z.real, p.sample_rate_hz, refine="none")
    steps = np.unique(np.round(np.diff(noise_free_bin), 3))
    bin_hz = p.fft_bin_hz
    slope = np.polyfit(alt, fm, 1)[0]
    max_bin_err = np.max(np.abs(noise_free_bin - p.beat_hz(alt)))

    ratios = crb_ratios((0.0, 10.0, 20.0), 500, rng)  # the bar's 500 trials, whatever --trials says
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(alt, f14 / 1e3, "k-", lw=1, label="eq. (14): 800 Hz/m")
    ax.step(alt, fb / 1e3, where="mid", color="C0", label=f"FFT peak bin (mean of {trials}, {snr_db:g} dB)")
    ax.fill_between(alt, fb_lo / 1e3, fb_hi / 1e3, color="C0", alpha=0.3, step="mid")
    ax.plot(alt, fm / 1e3, "C3--", lw=1, label="FFT + ML sub-bin refinement")
    ax.fill_between(alt, fm_lo / 1e3, fm_hi / 1e3, color="C3", alpha=0.3)
    ax.set_xlabel("altitude (m)")
    ax.set_ylabel("beat frequency (kHz)")
    ax.set_title(f"time window T/2, f_s 1 MS/s, N {p.n_samples}: bin {bin_hz:.1f} Hz = {bin_hz / 800:.3f} m")
    ax.legend(loc="upper left")
    ax.grid(alpha=0.3)
    claims = [
        Claim("beat per metre (eq. 14)", "800 Hz/m", f"{slope:.1f} Hz/m (fit of the refined FFT)",
              abs(slope - 800.55) < 2.0),
        Claim("the FFT estimate is a staircase of bin-wide steps", "stair (Fig. 5)",
              f"steps {', '.join(f'{s:g}' for s in steps)} Hz; bin f_s/N = {bin_hz:.1f} Hz",
              bool(set(steps) <= {0.0, round(bin_hz, 3)})),
        Claim("bin-only error within half a bin", f"<= {bin_hz / 2:.0f} Hz", f"{max_bin_err:.1f} Hz",
              max_bin_err <= bin_hz / 2 + 1e-6),
        Claim("refined FFT error", "(not given)", f"max |mean - eq.14| {np.max(np.abs(fm - p.beat_hz(alt))):.2f} Hz",
              bool(np.max(np.abs(fm - p.beat_hz(alt))) < 0.05 * bin_hz)),
    ]
    claims.append(Claim(
        "beat RMSE <= 1.2 sqrt(CRB_real), N 1024, beats >= 10 bins from DC/Nyquist, random offsets",
        "the project's bar: <= 1.2", ", ".join(f"{s:g} dB: ML {r['ml']:.3f} (three-bin {r['three_bin']:.3f})"
                                       for s, r in ratios.items()),
        bool(max(r["ml"] for r in ratios.values()) <= 1.2)))
    notes = [f"Per-sample SNR {snr_db:g} dB, {trials} runs per altitude, random phases; eq. (14) uses c = 3e8 "
             "(800 Hz/m), the simulation the exact c (800.55 Hz/m)."]
    cols = dict(altitude_m=alt, f_eq14_hz=f14, f_fft_bin_hz=fb, f_fft_bin_ci_lo_hz=fb_lo, f_fft_bin_ci_hi_hz=fb_hi,
                f_fft_ml_hz=fm, f_fft_ml_ci_lo_hz=fm_lo, f_fft_ml_ci_hi_hz=fm_hi)
    return FigureResult(cols, fig, claims, notes)


# --------------------------------------------------------------------------------------------------------
# Landing paper Figs. 6-9: time windows, level crossing vs FFT
# --------------------------------------------------------------------------------------------------------


def time_window_sweep(rng: np.random.Generator, trials: int, detector: str, altitudes_m: np.ndarray,
                      windows=TIME_WINDOWS, snr_db: float = 20.0):
    """Estimated beat (G, W, T) for altitudes x time windows x trials.

    detector : "lc" (real beat, one comparator), "lc_quadrature" (I and Q comparators), "fft_bin",
    "fft_ml". Hysteresis :data:`HYSTERESIS_SIGMA` noise standard deviations per channel.
    """
    p = landing_params(None)
    n_ramps = int(math.ceil(max(windows) * 2)) + 1
    z = unit_iq(p, altitudes_m, n_ramps=n_ramps)
    snr = 10 ** (snr_db / 10)
    out = np.empty((altitudes_m.size, len(windows), trials))
    for i in range(0, altitudes_m.size, 8):
        sl = slice(i, i + 8)
        g = z[sl].shape[0]
        ph = rng.uniform(0, 2 * np.pi, (g, trials))
        for j, w in enumerate(windows):
            zw = window_samples_of(p, z[sl], w)
            if detector == "lc_quadrature":
                x = add_noise(zw[:, None, :] * np.exp(1j * ph)[..., None], snr, rng)
                out[sl, j] = level_crossing_beats(x, p.sample_rate_hz, HYSTERESIS_SIGMA * math.sqrt(0.5 / snr))
                continue
            x = add_noise(trials_real(zw, ph), snr, rng)
            if detector == "lc":
                out[sl, j] = level_crossing_beats(x, p.sample_rate_hz, HYSTERESIS_SIGMA / math.sqrt(snr))
            else:
                out[sl, j] = estimate_beats(x, p.sample_rate_hz, refine="none" if detector == "fft_bin" else "ml")
    return out


def _window_figure(ctx: FigureContext, detector: str, title: str, paper_text: str, good_from: float):
    trials = ctx.trials_or(100)
    alt = np.arange(1.0, 50.0 + 1e-9, 1.0)
    est = time_window_sweep(ctx.rng, trials, detector, alt)
    truth = landing_params(0.5).beat_hz(alt)
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7, 7), sharex=True, gridspec_kw=dict(height_ratios=(3, 2)))
    ax.plot(alt, eq14_beat_hz(alt) / 1e3, "k-", lw=1, label="eq. (14)")
    cols = {"altitude_m": alt, "f_eq14_hz": eq14_beat_hz(alt)}
    rel = {}
    for j, w in enumerate(TIME_WINDOWS):
        m, lo, hi = mean_ci(est[:, j])
        line, = ax.plot(alt, m / 1e3, "o-", ms=2.5, lw=1, label=f"window {w:g} T (mean)")
        ax.plot(alt, est[:, j, 0] / 1e3, ":", lw=0.8, color=line.get_color())
        ax.fill_between(alt, lo / 1e3, hi / 1e3, alpha=0.25)
        cols[f"f_tw{w:g}_hz"] = m
        cols[f"f_tw{w:g}_ci_lo_hz"] = lo
        cols[f"f_tw{w:g}_ci_hi_hz"] = hi
        e_rel = np.abs(est[:, j] - truth[:, None]) / truth[:, None]
        em, elo, ehi = mean_ci(e_rel)
        ax2.semilogy(alt, np.maximum(em, 1e-5), "o-", ms=2.5, lw=1, color=line.get_color())
        ax2.fill_between(alt, np.maximum(elo, 1e-5), np.maximum(ehi, 1e-5), alpha=0.25, color=line.get_color())
        cols[f"rel_err_tw{w:g}"] = em
        rel[w] = float(np.mean(e_rel[alt >= 5]))
    ax.set_ylabel("detected frequency (kHz)")
    ax.set_title(title + " (dotted: one run)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax2.set_xlabel("altitude (m)")
    ax2.set_ylabel("mean |relative error|")
    ax2.grid(alpha=0.3, which="both")
    rel_txt = ", ".join(f"{w:g} T: {100 * r:.2f}%" for w, r in rel.items())
    claims = [
        Claim("1/10 T window unsatisfactory (error >= 3x that at 1/2 T)", paper_text,
              f"mean |rel. error| 5-50 m: {rel_txt}", rel[0.1] > 3 * rel[0.5]),
        Claim(f"satisfactory from {good_from:g} T", paper_text, f"{100 * rel[good_from]:.2f}% at {good_from:g} T",
              rel[good_from] < 0.03),
    ]
    if detector.startswith("lc"):
        claims.append(Claim("no significant improvement beyond 1/2 T", "Figs. 6-7",
                            f"{100 * rel[0.5]:.2f}% at 1/2 T vs {100 * rel[1.0]:.2f}% at 1 T",
                            rel[0.5] - rel[1.0] < 0.02))
    notes = [f"{trials} runs per point, per-sample SNR 20 dB, real sampling 1 MS/s; windows longer than a ramp "
             "(T/2) join consecutive up and down ramps (blanked samples dropped).",
             f"Comparator hysteresis +/-{HYSTERESIS_SIGMA:g} noise standard deviations per channel "
             "(the signal amplitude is 14 sigma at 20 dB)." if detector.startswith("lc") else
             "FFT: boxcar window, the peak bin (the paper's detector)."]
    return FigureResult(cols, fig, claims, notes)


@figure("landing_fig6", "Frequency vs altitude, level crossing, no quadrature beat, five time windows",
        "landing paper Fig. 6")
def landing_fig6(ctx: FigureContext) -> FigureResult:
    return _window_figure(ctx, "lc", "level crossing, real beat", "poor at 1/10 T, no gain after 1/2 T", 0.5)


@figure("landing_fig7", "Frequency vs altitude, level crossing with quadrature beat, five time windows",
        "landing paper Fig. 7")
def landing_fig7(ctx: FigureContext) -> FigureResult:
    return _window_figure(ctx, "lc_quadrature", "level crossing, quadrature beat (I and Q counted)",
                          "poor at 1/10 T; 1/4 T satisfactory with quadrature", 0.25)


@figure("landing_fig8", "Frequency vs altitude, FFT, no quadrature beat, five time windows",
        "landing paper Fig. 8")
def landing_fig8(ctx: FigureContext) -> FigureResult:
    return _window_figure(ctx, "fft_bin", "FFT peak bin, real beat",
                          "strong distortion at 1/10 T, satisfactory from 1/4 T", 0.25)


@figure("landing_fig9", "The three detectors overlaid, level crossing scaled to the FFT, window T/2",
        "landing paper Fig. 9")
def landing_fig9(ctx: FigureContext) -> FigureResult:
    rng = ctx.rng
    trials = ctx.trials_or(100)
    alt = np.arange(1.0, 50.0 + 1e-9, 1.0)
    ests = {d: time_window_sweep(rng, trials, d, alt, windows=(0.5,))[:, 0].mean(axis=-1)
            for d in ("fft_ml", "lc", "lc_quadrature")}
    truth = landing_params(0.5).beat_hz(alt)
    scale = {d: float(np.dot(ests["fft_ml"], e) / np.dot(e, e)) for d, e in ests.items()}
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(alt, eq14_beat_hz(alt) / 1e3, "k-", lw=1, label="eq. (14)")
    labels = {"fft_ml": "FFT (refined)", "lc": "level crossing", "lc_quadrature": "level crossing, quadrature"}
    cols = {"altitude_m": alt, "f_eq14_hz": eq14_beat_hz(alt)}
    dev = {}
    for d, e in ests.items():
        ax.plot(alt, scale[d] * e / 1e3, "o-", ms=2.5, lw=1, label=f"{labels[d]} x {scale[d]:.4f}")
        cols[f"f_{d}_hz"] = e
        cols[f"f_{d}_scaled_hz"] = scale[d] * e
        dev[d] = float(np.max(np.abs(scale[d] * e - truth)[alt >= 5] / truth[alt >= 5]))
    ax.set_xlabel("altitude (m)")
    ax.set_ylabel("detected frequency (kHz)")
    ax.set_title("time window T/2, level crossing scaled to the FFT")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    claims = [Claim("the three curves overlap after scaling (linearity)", "overlapped (Fig. 9)",
                    ", ".join(f"{labels[d]}: max dev {100 * v:.2f}%" for d, v in dev.items()),
                    max(dev.values()) < 0.05)]
    notes = [f"Mean of {trials} runs per altitude at 20 dB; scale factors fitted by least squares to the FFT curve."]
    return FigureResult(cols, fig, claims, notes)


# --------------------------------------------------------------------------------------------------------
# Landing paper Fig. 11: relative error vs SNR
# --------------------------------------------------------------------------------------------------------


def if_noise(shape, sample_rate_hz: float, if_bandwidth_hz: float | None, rng: np.random.Generator,
             complex_: bool = False) -> np.ndarray:
    """Unit-variance Gaussian noise, white to f_s/2 or through a 4th-order Butterworth IF low-pass at
    ``if_bandwidth_hz`` (circular filtering, :func:`radar.channel.filter_stationary_noise`), renormalized
    so that the per-sample SNR keeps its meaning (signal variance over noise variance at the ADC)."""
    from radar.channel import filter_stationary_noise

    n = rng.standard_normal(shape)
    if complex_:
        n = (n + 1j * rng.standard_normal(shape)) * math.sqrt(0.5)
    if if_bandwidth_hz is None:
        return n
    n = filter_stationary_noise(n, sample_rate_hz, lambda f: 1.0 / np.sqrt(1.0 + (np.abs(f) / if_bandwidth_hz) ** 8))
    # |H|^2 integrates to about 1.026 B_IF: the power lost is deterministic, restore unit variance exactly
    return n / math.sqrt(np.mean(np.abs(n) ** 2))


def fig11_errors(snr_db, trials: int, rng: np.random.Generator, *, altitude_m: float = 10.0,
                 hysteresis_sigma=(HYSTERESIS_SIGMA,), if_bandwidth_hz: float | None = None):
    """Absolute relative beat error (S, T) of the FFT (ML-refined, boxcar) and of the level-crossing
    detectors at ``altitude_m``, window T/2, real sampling 1 MS/s, noise white up to f_s/2 (or through an IF
    low-pass of ``if_bandwidth_hz``).

    Returns a dict: ``fft``, and ``lc_h{k}``, ``lcq_h{k}`` for each hysteresis k (noise sigmas).
    """
    snr_db = np.atleast_1d(np.asarray(snr_db, dtype=float))
    p = landing_params(0.5)
    z = unit_iq(p, [altitude_m])[0, 0]
    truth = p.beat_hz(altitude_m)
    out = {"fft": np.empty((snr_db.size, trials))}
    for k in hysteresis_sigma:
        out[f"lc_h{k:g}"] = np.empty((snr_db.size, trials))
        out[f"lcq_h{k:g}"] = np.empty((snr_db.size, trials))
    for i, s_db in enumerate(snr_db):
        snr = 10 ** (s_db / 10)
        ph = rng.uniform(0, 2 * np.pi, trials)
        zq = z[None, :] * np.exp(1j * ph)[:, None]
        x = math.sqrt(2) * zq.real + if_noise(zq.shape, p.sample_rate_hz, if_bandwidth_hz, rng) / math.sqrt(snr)
        xq = zq + if_noise(zq.shape, p.sample_rate_hz, if_bandwidth_hz, rng, complex_=True) / math.sqrt(snr)
        out["fft"][i] = np.abs(estimate_beats(x, p.sample_rate_hz) - truth) / truth
        for k in hysteresis_sigma:
            out[f"lc_h{k:g}"][i] = np.abs(level_crossing_beats(x, p.sample_rate_hz, k / math.sqrt(snr)) - truth) / truth
            out[f"lcq_h{k:g}"][i] = np.abs(
                level_crossing_beats(xq, p.sample_rate_hz, k * math.sqrt(0.5 / snr)) - truth) / truth
    return out


@figure("landing_fig11", "Relative altitude error vs SNR: FFT vs level crossing (with and without quadrature)",
        "landing paper Fig. 11")
def landing_fig11(ctx: FigureContext) -> FigureResult:
    trials = ctx.trials_or(100)
    snr_db = np.arange(-30.0, 40.0 + 1e-9, 2.0)
    hs = (1.0, HYSTERESIS_SIGMA, 3.0)
    err = fig11_errors(snr_db, trials, ctx.rng, hysteresis_sigma=hs)
    h = f"{HYSTERESIS_SIGMA:g}"
    series = {"fft": "FFT (ML refinement, boxcar)", f"lc_h{h}": "level crossing",
              f"lcq_h{h}": "level crossing, quadrature"}
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    cols = {"snr_db": snr_db}
    names = {"fft": "rel_err_fft", f"lc_h{h}": "rel_err_lc", f"lcq_h{h}": "rel_err_lc_quadrature"}
    for key, label in series.items():
        m, lo, hi = mean_ci(err[key])
        ax.semilogy(snr_db, m, "o-", ms=3, label=label)
        ax.fill_between(snr_db, np.maximum(lo, 1e-6), hi, alpha=0.25)
        cols[names[key]] = m
        cols[names[key] + "_ci_lo"] = lo
        cols[names[key] + "_ci_hi"] = hi
    for k in hs:
        if k != HYSTERESIS_SIGMA:
            cols[f"rel_err_lc_quadrature_h{k:g}"] = err[f"lcq_h{k:g}"].mean(axis=-1)
    ax.axhline(0.05, color="k", ls=":", lw=1, label="5% error")
    x_fft = crossing_snr_db(snr_db, cols["rel_err_fft"], 0.05)
    x_lcq = crossing_snr_db(snr_db, cols["rel_err_lc_quadrature"], 0.05)
    x_lc = crossing_snr_db(snr_db, cols["rel_err_lc"], 0.05)
    margins = {k: crossing_snr_db(snr_db, err[f"lcq_h{k:g}"].mean(axis=-1), 0.05) - x_fft for k in hs}
    err_if = fig11_errors(snr_db, trials, ctx.rng, if_bandwidth_hz=FIG11_IF_HZ)
    cols["rel_err_fft_if100k"] = err_if["fft"].mean(axis=-1)
    cols["rel_err_lc_quadrature_if100k"] = err_if[f"lcq_h{h}"].mean(axis=-1)
    x_fft_if = crossing_snr_db(snr_db, cols["rel_err_fft_if100k"], 0.05)
    x_lcq_if = crossing_snr_db(snr_db, cols["rel_err_lc_quadrature_if100k"], 0.05)
    ax.semilogy(snr_db, cols["rel_err_fft_if100k"], "C0:", lw=1, label="FFT, 100 kHz IF filter")
    ax.semilogy(snr_db, cols["rel_err_lc_quadrature_if100k"], "C2:", lw=1, label="LC quadrature, 100 kHz IF")
    ax.annotate("", xy=(x_fft, 0.05), xytext=(x_fft + 15, 0.05), arrowprops=dict(arrowstyle="<->", color="C3"))
    ax.text(x_fft + 7.5, 0.065, "paper: >= 15 dB", color="C3", ha="center", fontsize=8)
    ax.set_xlabel("per-sample SNR (dB)")
    ax.set_ylabel("mean |relative error|")
    ax.set_ylim(1e-5, 100)
    ax.set_title("altitude 10 m, window T/2, f_s 1 MS/s real, noise to 500 kHz")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    margin = x_lcq - x_fft
    claims = [
        Claim("FFT margin over the quadrature level crossing at 5% error", ">= 15 dB",
              f"{margin:.1f} dB (FFT {x_fft:.1f} dB, LC quadrature {x_lcq:.1f} dB, LC {x_lc:.1f} dB)",
              bool(margin >= 15)),
        Claim("margin with a 100 kHz IF low-pass (4th order) at the same per-sample SNR", ">= 15 dB",
              f"{x_lcq_if - x_fft_if:.1f} dB (FFT {x_fft_if:.1f} dB, LC quadrature {x_lcq_if:.1f} dB)", None,
              "quoted: band-limiting the noise at a fixed per-sample SNR helps the counter and costs the FFT; "
              "the paper states neither its IF bandwidth nor its hysteresis"),
        Claim("margin vs the comparator hysteresis", "(not given)",
              ", ".join(f"+/-{k:g} sigma: {v:.1f} dB" for k, v in margins.items()), None,
              "the level-crossing curves depend on the hysteresis; the paper does not state it"),
    ]
    notes = [f"{trials} runs per SNR point (the paper's count); per-sample SNR (eq. 25); sample rate 1 MS/s real "
             "(I/Q at 1 MS/s for the quadrature counter); IF bandwidth f_s/2 = 500 kHz, white; one SNR is one link for "
             "both, the real IF's band holding the image sideband's noise.",
             f"Comparator hysteresis +/-{HYSTERESIS_SIGMA:g} noise standard deviations per channel (set against "
             "the receiver's noise floor, so at low SNR the comparator still toggles on noise).",
             "Level-crossing frequency: toggles / (2 T_w), quadrature (I + Q toggles) / (4 T_w).",
             "Dotted: noise through a 100 kHz 4th-order IF low-pass, compared at equal per-sample SNR (eq. 25). At "
             "equal echo power and noise density that IF has a 7 dB higher per-sample SNR than noise white to "
             "500 kHz, so on a noise-density axis the FFT curve barely moves and the counter gains."]
    return FigureResult(cols, fig, claims, notes)


# --------------------------------------------------------------------------------------------------------
# Landing paper Figs. 13-15: multipath
# --------------------------------------------------------------------------------------------------------


def fig13_estimates(sir_db, trials: int, rng: np.random.Generator, *, los_m: float = 10.0,
                    nlos_m: float = 15.0, snr_db: float = 20.0) -> np.ndarray:
    """Estimated range (S, T) with a LOS and one interfering path at SIR (eq. 26), FFT (boxcar, ML)."""
    sir_db = np.atleast_1d(np.asarray(sir_db, dtype=float))
    p = landing_params(0.5)
    z = unit_iq(p, [los_m, nlos_m])[:, 0]
    out = np.empty((sir_db.size, trials))
    for i, s in enumerate(sir_db):
        ph = rng.uniform(0, 2 * np.pi, (2, trials))
        a_int = 10 ** (-s / 20)
        zz = z[0][None] * np.exp(1j * ph[0])[:, None] + a_int * z[1][None] * np.exp(1j * ph[1])[:, None]
        x = add_noise(math.sqrt(2) * zz.real, 10 ** (snr_db / 10), rng)
        out[i] = p.range_from_beat_m(estimate_beats(x, p.sample_rate_hz))
    return out


@figure("landing_fig13", "Relative altitude error vs SIR, LOS 10 m, interferer 15 m", "landing paper Fig. 13")
def landing_fig13(ctx: FigureContext) -> FigureResult:
    trials = ctx.trials_or(100)
    sir = np.arange(-15.0, 15.0 + 1e-9, 1.0)
    est = fig13_estimates(sir, trials, ctx.rng)
    bin_m = landing_params(0.5).fft_bin_range_m
    rel = np.abs(est - 10.0) / 10.0
    m, lo, hi = mean_ci(rel)
    p_los = np.mean(np.abs(est - 10.0) < bin_m, axis=-1)
    p_int = np.mean(np.abs(est - 15.0) < bin_m, axis=-1)
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax.plot(sir, m, "o-", ms=3, label=f"simulation (mean of {trials})")
    ax.fill_between(sir, lo, hi, alpha=0.3)
    ax.axhline(0.5, color="k", ls=":", lw=1, label="interferer detected: 0.5")
    ax.set_ylabel("mean |relative altitude error|")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    for pr, lab in ((p_los, "LOS reported"), (p_int, "interferer reported")):
        k_lo, k_hi = wilson_ci(pr * trials, trials)
        ax2.plot(sir, pr, "o-", ms=3, label=lab)
        ax2.fill_between(sir, k_lo, k_hi, alpha=0.3)
    ax2.axhline(0.95, color="k", ls=":", lw=1)
    ax2.set_xlabel("SIR (dB)")
    ax2.set_ylabel("fraction of trials")
    ax2.legend(fontsize=8)
    ax2.grid(alpha=0.3)
    fig.suptitle("LOS 10 m, NLOS 15 m, FFT (boxcar, ML), window T/2, SNR 20 dB")
    low = sir <= -3
    high = sir >= 3
    claims = [
        Claim("interferer reported at SIR <= -3 dB", "interferer detected near and below 0 dB",
              f"min fraction {p_int[low].min():.2f}", bool(p_int[low].min() >= 0.95)),
        Claim("LOS reported at SIR >= +3 dB", "error falls as SIR rises", f"min fraction {p_los[high].min():.2f}",
              bool(p_los[high].min() >= 0.95)),
    ]
    cols = dict(sir_db=sir, rel_err=m, rel_err_ci_lo=lo, rel_err_ci_hi=hi, p_los=p_los, p_interferer=p_int)
    notes = [f"Per-sample SNR of the LOS 20 dB, random phases of both paths, {trials} runs per point. 'Reported' = "
             f"the estimate within one FFT bin ({bin_m:.2f} m) of that path's range.",
             "The hand-over sits near +1.5 dB rather than 0 dB: the peak search compares bins, the LOS beat lies "
             "1/3 bin off the grid (boxcar scalloping loss 1.65 dB) while the 15 m beat falls on a bin."]
    return FigureResult(cols, fig, claims, notes)


FIG14_RANGES_M = (2.0, 5.0, 10.0)  # NLOS1, NLOS2, LOS


def fig14_signal(rng: np.random.Generator, snr_db: float = 20.0, trials: int = 1) -> np.ndarray:
    """(T, N) real beat of the three paths of Fig. 14, path power ~ R^-2 (beam-filling, extended-target
    radar equation), noise at ``snr_db`` per sample relative to the LOS (10 m) path."""
    p = landing_params(0.5)
    r = np.array(FIG14_RANGES_M)
    z = unit_iq(p, r)[:, 0]
    amp = r[-1] / r  # LOS amplitude 1, power ~ R^-2
    ph = rng.uniform(0, 2 * np.pi, (trials, r.size))
    zz = np.einsum("tk,kn->tn", amp * np.exp(1j * ph), z)
    return add_noise(math.sqrt(2) * zz.real, 10 ** (snr_db / 10), rng)


@figure("landing_fig14", "Spectrum of LOS 10 m with NLOS paths at 2 m and 5 m, Chebyshev window",
        "landing paper Fig. 14")
def landing_fig14(ctx: FigureContext) -> FigureResult:
    trials = ctx.trials_or(100)
    x = fig14_signal(ctx.rng, trials=trials)  # the figure's only random draws
    p = landing_params(0.5)
    gate_m = 1.0
    found = np.full((trials, 3), np.nan)
    for t in range(trials):  # one spectrum per trial: peak lists have data-dependent lengths
        pk = spectrum_peaks(x[t], p.sample_rate_hz, window=("chebwin", 50), zero_pad=8,
                            min_beat_hz=p.beat_hz(gate_m), max_peaks=3)
        r = np.sort(p.range_from_beat_m(pk.frequency_hz))
        found[t, : r.size] = r
    err = found - np.array(FIG14_RANGES_M)
    ok = np.all(np.abs(err) <= 0.2, axis=1)
    freq, spec = beat_spectrum(x[0], p.sample_rate_hz, window=("chebwin", 50), zero_pad=8)
    _, spec_box = beat_spectrum(x[0], p.sample_rate_hz, window="boxcar", zero_pad=8)
    rng_axis = p.range_from_beat_m(freq)
    keep = rng_axis <= 20
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    db = 20 * np.log10(np.abs(spec) + 1e-12)
    ax.plot(rng_axis[keep], 20 * np.log10(np.abs(spec_box[keep]) + 1e-12), color="0.6", lw=0.8, label="boxcar")
    ax.plot(rng_axis[keep], db[keep], "C0", lw=1.2, label="Chebyshev 50 dB")
    for r in FIG14_RANGES_M:
        ax.axvline(r, color="k", ls=":", lw=0.8)
    ax.axvspan(0, gate_m, color="C3", alpha=0.15, label=f"minimum-range gate {gate_m:g} m")
    ax.plot(found[0], np.interp(found[0], rng_axis, db), "rv", label="peaks found")
    ax.set_xlabel("range (m)")
    ax.set_ylabel("|X| (dB)")
    ax.set_ylim(db[keep].max() - 90, db[keep].max() + 5)
    ax.set_title("LOS 10 m, NLOS1 2 m, NLOS2 5 m, window T/2, power ~ R^-2")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    claims = [Claim("peaks at 2, 5 and 10 m within +/-0.2 m", "2, 5, 10 m (Fig. 14)",
                    f"{100 * ok.mean():.0f}% of {trials} trials; max |error| {np.nanmax(np.abs(err)):.3f} m",
                    bool(ok.all()))]
    m, lo, hi = mean_ci(found.T)
    cols = dict(range_true_m=np.array(FIG14_RANGES_M), range_found_mean_m=m, range_found_ci_lo_m=lo,
                range_found_ci_hi_m=hi, max_abs_error_m=np.nanmax(np.abs(err), axis=0))
    notes = ["Path power ~ R^-2 (extended target), the 2 m path 14 dB above the LOS; LOS per-sample SNR 20 dB; "
             "Chebyshev 50 dB window, zero padding x8, log-parabola peak refinement; minimum-range gate 1 m."]
    return FigureResult(cols, fig, claims, notes)


@figure("landing_fig15", "Detected frequency, LOS mixed with NLOS paths of longer delay", "landing paper Fig. 15")
def landing_fig15(ctx: FigureContext) -> FigureResult:
    rng = ctx.rng
    trials = ctx.trials_or(20)
    p = landing_params(0.5)
    los_ns = np.array([5.0, 10.0, 20.0, 40.0, 66.7])
    nlos_ns = np.arange(2.5, 200.0 + 1e-9, 2.5)
    z_nlos = unit_iq(p, nlos_ns * 1e-9 * C / 2)[:, 0]
    z_los = unit_iq(p, los_ns * 1e-9 * C / 2)[:, 0]
    est = np.empty((los_ns.size, nlos_ns.size, trials))
    for i in range(los_ns.size):
        amp = (los_ns[i] / nlos_ns) ** 2  # amplitude ~ R^-2: SIR = 40 log10(R_nlos / R_los)
        ph = rng.uniform(0, 2 * np.pi, (2, nlos_ns.size, trials))
        zz = (z_los[i][None, None] * np.exp(1j * ph[0])[..., None]
              + (amp[:, None] * np.exp(1j * ph[1]))[..., None] * z_nlos[:, None, :])
        x = add_noise(math.sqrt(2) * zz.real, 10 ** 3.0, rng)
        est[i] = estimate_beats(x, p.sample_rate_hz)
    f_los = p.beat_hz(los_ns * 1e-9 * C / 2)
    two_bins_ns = 2 * (2 * p.fft_bin_range_m / C) * 1e9  # round-trip delay of two FFT bins
    longer = nlos_ns[None, :] >= los_ns[:, None] + two_bins_ns
    dev_bins = np.abs(est - f_los[:, None, None]) / p.fft_bin_hz
    max_dev = float(np.max(np.where(longer[..., None], dev_bins, 0.0)))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    cols = {"nlos_delay_ns": nlos_ns}
    for i, d in enumerate(los_ns):
        mm, lo, hi = mean_ci(est[i])
        ax.plot(nlos_ns, mm / 1e3, "o--", ms=2.5, lw=1, label=f"LOS RTT {d:g} ns")
        ax.fill_between(nlos_ns, lo / 1e3, hi / 1e3, alpha=0.25)
        ax.axhline(f_los[i] / 1e3, color="k", lw=0.5, ls=":")
        cols[f"f_los{d:g}ns_hz"] = mm
    ax.set_xlabel("NLOS round-trip delay (ns)")
    ax.set_ylabel("detected frequency (kHz)")
    ax.set_title("LOS + one NLOS path, power ~ R^-4, SNR 30 dB, FFT (boxcar, ML), window T/2")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    claims = [Claim("detected frequency stays at the LOS when the NLOS is longer (SIR > 0)",
                    "fairly constant (Fig. 15)",
                    f"max deviation {max_dev:.3f} bin for NLOS >= 2 bins longer", bool(max_dev < 0.5))]
    notes = [f"{trials} runs per point, random phases; NLOS shorter than the LOS is stronger (R^-4) and is detected "
             "instead, as the paper notes for obstacles nearer than the ground.", f"bin {p.fft_bin_hz:.0f} Hz."]
    return FigureResult(cols, fig, claims, notes)
