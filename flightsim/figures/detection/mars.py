"""The Mars paper's detection figures (Yonemura et al., 24.15 GHz altimeter), reproduced.

Fig. 9 (probability of a false beat estimate), Figs. 16-17 (the bench against a wall: coupling, high-pass
and noise through :func:`radar.channel.receive`), and an extension, the Doppler of a pitched aircraft with
triangle vs up-ramp-only (sawtooth) ranging. The trials are :mod:`flightsim.figures.detection.common`'s.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from flightsim.figures import Claim, FigureContext, FigureResult, figure, pyplot
from flightsim.figures.detection.common import C, add_noise, crossing_snr_db, mean_ci, trials_real, unit_iq, wilson_ci
from radar import presets
from radar.channel import ReceiverParams, receive
from radar.detection import (
    beat_spectrum,
    estimate_beats,
    false_beat_probability,
    is_false_estimate,
    triangle_range_velocity,
    vertical_range_m,
)
from radar.paths import PathSet
from radar.waveform import FMCWParams

# --------------------------------------------------------------------------------------------------------
# Mars paper Fig. 9: probability of a false beat estimate
# --------------------------------------------------------------------------------------------------------


def mars_params() -> FMCWParams:
    """The Mars altimeter: Table II sweep (24.15 GHz, 72.6 MHz, f_m 66.7 Hz triangle) sampled at 400 kS/s,
    N 1024 real samples a ramp, ranges up to 3 km."""
    return FMCWParams(carrier_hz=24.15e9, sweep_bandwidth_hz=72.6e6, modulation_hz=66.7, sample_rate_hz=400e3,
                      shape="triangle", sampling="real", samples_per_ramp=1024, max_range_m=3000.0)


def mars_fig9_params() -> tuple[FMCWParams, float]:
    """:func:`mars_params` and the range whose beat is 10 kHz."""
    p = mars_params()
    return p, float(p.range_from_beat_m(10e3))


def simulate_p_false(snr_db, trials: int, rng: np.random.Generator, chunk: int = 5000):
    """Count of false beat estimates (more than one bin from 10 kHz) per SNR, FFT peak bin (boxcar)."""
    p, r = mars_fig9_params()
    z = unit_iq(p, [r])[0, 0]
    f_true = p.beat_hz(r)
    counts = np.zeros(np.size(snr_db), dtype=np.int64)
    for i, s_db in enumerate(np.atleast_1d(snr_db)):
        done = 0
        while done < trials:
            m = min(chunk, trials - done)
            x = add_noise(trials_real(z[None], rng.uniform(0, 2 * np.pi, (1, m)))[0], 10 ** (s_db / 10), rng)
            f = estimate_beats(x, p.sample_rate_hz, refine="none")
            counts[i] += int(is_false_estimate(f, f_true, p.sample_rate_hz, p.n_samples).sum())
            done += m
    return counts, f_true


@figure("mars_fig9", "Probability of a false beat estimate vs SNR (real 10 kHz, 400 kS/s, N 1024, boxcar)",
        "Mars paper Fig. 9")
def mars_fig9(ctx: FigureContext) -> FigureResult:
    from scipy.optimize import brentq

    trials = ctx.trials_or(50000)
    snr_db = np.arange(-20.0, -4.0 + 1e-9, 1.0)
    counts, f_true = simulate_p_false(snr_db, trials, ctx.rng)
    p_sim = counts / trials
    lo, hi = wilson_ci(counts, trials)
    fine = np.arange(-20.0, 7.0 + 1e-9, 0.25)
    p_cf_fine = false_beat_probability(10 ** (fine / 10), 1024, f_true, 400e3)
    p_cf = false_beat_probability(10 ** (snr_db / 10), 1024, f_true, 400e3)
    crossing = brentq(lambda s: np.log10(false_beat_probability(10 ** (s / 10), 1024, f_true, 400e3)) + 4,
                      -14, -6, xtol=0.01)
    sd = np.sqrt(np.maximum(p_cf * (1 - p_cf), 1e-300) / trials)
    zscore = np.abs(p_sim - p_cf) / np.maximum(sd, 1e-300)
    valid = p_cf * trials >= 5
    sim_cross = crossing_snr_db(snr_db, np.where(p_sim > 0, p_sim, 1e-12), 1e-4)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.semilogy(fine, np.maximum(p_cf_fine, 1e-12), "k-", lw=1, label="closed form (outlier probability)")
    ax.errorbar(snr_db, np.where(p_sim > 0, p_sim, np.nan), yerr=[p_sim - lo, hi - p_sim], fmt="o", ms=3,
                capsize=2, label=f"simulation, {trials} trials, 95% CI")
    ax.axhline(1e-4, color="C3", ls=":", lw=1, label="1e-4 (1800 estimates per flight)")
    ax.axvline(crossing, color="C0", ls="--", lw=1, label=f"closed form crosses 1e-4 at {crossing:.1f} dB")
    ax.axvline(6.0, color="C3", ls="--", lw=1, label="paper: SNR must exceed 6 dB")
    ax.set_ylim(1e-7, 1.5)
    ax.set_xlabel("per-sample SNR (dB), A^2 / (2 sigma^2)")
    ax.set_ylabel("probability of a false f_b estimate")
    ax.set_title("real 10 kHz beat, f_s 400 kS/s, N 1024, boxcar; false = more than one bin away")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    claims = [
        Claim("simulation agrees with the closed form within Monte Carlo error", "(closed form: this project)",
              f"max |z| {zscore[valid].max():.2f} over {int(valid.sum())} points with >= 5 expected",
              bool(zscore[valid].max() < 4.0)),
        Claim("SNR of the 1e-4 crossing (closed form)", "6 dB", f"{crossing:.2f} dB (simulation {sim_cross:.1f} dB)",
              None, "under eq. (25)'s per-sample SNR the 6 dB is not reproduced; about -10.5 dB expected"),
        Claim("1e-4 crossing near -10.5 dB per-sample SNR", "about -10.5 dB under eq. (25)", f"{crossing:.2f} dB",
              bool(abs(crossing + 10.5) < 0.6)),
    ]
    notes = [f"Beat from the synthesis: Table II sweep at {mars_fig9_params()[1]:.1f} m gives {f_true:.1f} Hz "
             "(25.6 bins: scalloped between two bins); random phase per trial; the paper's trial count is not stated.",
             "Closed form: independent non-central chi-square bins (Rician signal bins with the boxcar's scalloping "
             "and leakage, Rayleigh noise bins), the two bins within one bin of the tone not false, integrated "
             "numerically over the bin power and averaged over the phase.",
             "Post-FFT SNR at the crossing: 10 log10(N/2) + SNR = 27.1 dB - 10.1 dB = 17 dB; the paper's 6 dB may "
             "be a different SNR definition (it is not stated)."]
    cols = dict(snr_db=snr_db, p_false=p_sim, p_false_ci_lo=lo, p_false_ci_hi=hi, p_false_closed_form=p_cf,
                false_count=counts, trials=np.full(snr_db.size, trials))
    return FigureResult(cols, fig, claims, notes)


# --------------------------------------------------------------------------------------------------------
# Mars paper Figs. 16-17: the bench against a wall
# --------------------------------------------------------------------------------------------------------

BENCH = presets.get("mars_bench")  # Tables III-V: 19 dBm, 21 dBi, 200 MHz, f_m 1 kHz, 2.25 m internal delay
BENCH_TX_W = BENCH.budget.tx_power_w
BENCH_GAIN = BENCH.budget.tx_gain
BENCH_ISOLATION_DB = 40.0  # assumed tx-rx antenna isolation of the coupling leak
BENCH_WALL_REFLECTION = 0.5  # |Gamma| of concrete at normal incidence (assumed)
BENCH_INTERNAL_M = BENCH.installation_delay_s * C / 2  # internal (cable) delay as an equivalent range, 2.25 m
BENCH_COUPLING_M = 1.5  # coupling path equivalent range (the 4 kHz spur)


def bench_params() -> FMCWParams:
    """The Mars bench (Tables III-V): 24.15 GHz, 200 MHz, f_m 1 kHz triangle, 400 kS/s, 2.25 m internal delay."""
    return dataclasses.replace(BENCH.fmcw, max_range_m=30.0)  # the bench measured 5-24 m


def bench_receiver(highpass: bool) -> ReceiverParams:
    return BENCH.receiver(noise_figure_db=10.0, highpass_hz=BENCH.highpass_hz if highpass else None,
                          highpass_order=4, coupling_range_m=BENCH_COUPLING_M,
                          coupling_power_w=BENCH_TX_W * 10 ** (-BENCH_ISOLATION_DB / 10), coupling_phase_rad=0.7)


def bench_wall_paths(range_m, rng: np.random.Generator) -> PathSet:
    """One specular wall path per range (elements = ranges): image theory, P_r = P_t G^2 lambda^2 |Gamma|^2 /
    ((4 pi)^2 (2R)^2), random phase."""
    r = np.atleast_1d(np.asarray(range_m, dtype=float))
    lam = C / 24.15e9
    p_r = BENCH_TX_W * BENCH_GAIN**2 * lam**2 * BENCH_WALL_REFLECTION**2 / ((4 * np.pi) ** 2 * (2 * r) ** 2)
    amp = np.sqrt(p_r) * np.exp(1j * rng.uniform(0, 2 * np.pi, r.size))
    return PathSet(n_elements=r.size, element=np.arange(r.size), delay_s=2 * r / C, delay_rate=np.zeros(r.size),
                   amplitude=amp)


def bench_ranges(range_m, rng: np.random.Generator, highpass: bool, frames: int = 1):
    """Estimated wall range (R, frames), m: up and down ramp beats (ML, boxcar, zero padding x8) averaged,
    the internal delay removed (calibrated out)."""
    p = bench_params()
    r = np.atleast_1d(np.asarray(range_m, dtype=float))
    rr = np.repeat(r, frames)  # frames batched as receive elements
    y = receive(p, bench_wall_paths(rr, rng), bench_receiver(highpass), rng, n_ramps=2)  # (R frames, 2, N)
    beats = estimate_beats(y, p.sample_rate_hz, zero_pad=8)
    return p.range_from_beat_m(beats.mean(axis=-1)).reshape(r.size, frames)


@figure("mars_fig16", "Bench spectra at 10 m: the coupling spur without and with the 15 kHz high-pass",
        "Mars paper Fig. 16")
def mars_fig16(ctx: FigureContext) -> FigureResult:
    from radar.channel import highpass_response

    rng = ctx.rng
    p = bench_params()
    spectra = {}
    est = {}
    for hp in (False, True):
        y = receive(p, bench_wall_paths(10.0, rng), bench_receiver(hp), rng, n_ramps=1)[0, 0]
        freq, spec = beat_spectrum(y, p.sample_rate_hz, window="boxcar", zero_pad=8)
        spectra[hp] = 20 * np.log10(np.abs(spec) + 1e-30)
        est[hp] = float(estimate_beats(y, p.sample_rate_hz, zero_pad=8))
    spur_hz = p.slope_hz_per_s * 2 * BENCH_COUPLING_M / C
    wall_hz = p.beat_hz(10.0)
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for ax, hp, lab in ((a1, False, "(a) no high-pass"), (a2, True, "(b) 15 kHz high-pass (4th-order Butterworth)")):
        ax.plot(freq / 1e3, spectra[hp], lw=1)
        ax.axvline(spur_hz / 1e3, color="C3", ls=":", lw=1, label=f"coupling {spur_hz / 1e3:.1f} kHz (paper: ~4 kHz)")
        ax.axvline(wall_hz / 1e3, color="k", ls=":", lw=1, label=f"wall at 10 m: {wall_hz / 1e3:.1f} kHz")
        ax.axvline(est[hp] / 1e3, color="C2", ls="--", lw=1, label=f"peak found {est[hp] / 1e3:.1f} kHz")
        ax.set_ylabel("|X| (dB re sqrt(W))")
        ax.set_title(lab, fontsize=9)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    h = highpass_response(bench_receiver(True))
    a2.plot(freq / 1e3, 20 * np.log10(np.abs(h(np.maximum(freq, 1.0)))) + spectra[True].max(), "0.6", lw=0.8,
            label="|H| of the high-pass (shifted)")
    for ax, hp in ((a1, False), (a2, True)):
        ax.set_ylim(np.percentile(spectra[hp], 1) - 15, spectra[hp].max() + 8)
    a2.set_xlabel("beat frequency (kHz)")
    a2.set_xlim(0, 100)
    r_no, r_hp = p.range_from_beat_m(est[False]), p.range_from_beat_m(est[True])
    claims = [
        Claim("without the high-pass the coupling spur wins the peak search", "spur ~4 kHz, false range (Fig. 16a)",
              f"peak {est[False] / 1e3:.2f} kHz -> {r_no:.2f} m", bool(abs(est[False] - spur_hz) < p.fft_bin_hz)),
        Claim("the 15 kHz high-pass restores the wall at 10 m", "R = 10 m (Fig. 16b)", f"{r_hp:.3f} m",
              bool(abs(r_hp - 10.0) < 0.2)),
    ]
    notes = ["Bench: 19 dBm, 21 dBi, B 200 MHz, f_m 1 kHz triangle, f_s 400 kS/s, one up ramp "
             f"({p.n_samples} samples, zero padded x8), internal delay {BENCH_INTERNAL_M} m equivalent calibrated out.",
             f"Assumed: coupling leak {BENCH_ISOLATION_DB:g} dB below the transmitter at {BENCH_COUPLING_M} m "
             f"equivalent; wall as a specular mirror with |Gamma| {BENCH_WALL_REFLECTION}; noise figure 10 dB."]
    cols = dict(frequency_hz=freq, spectrum_db_no_highpass=spectra[False], spectrum_db_highpass=spectra[True])
    return FigureResult(cols, fig, claims, notes)


@figure("mars_fig17", "Bench: estimated range vs tape-measured range, 5-24 m", "Mars paper Fig. 17")
def mars_fig17(ctx: FigureContext) -> FigureResult:
    frames = ctx.trials_or(10)
    rng = ctx.rng
    r = np.arange(5.0, 24.0 + 1e-9, 1.0)
    est_hp = bench_ranges(r, rng, True, frames)
    est_no = bench_ranges(r, rng, False, frames)
    err = est_hp - r[:, None]
    std = float(np.std(err))
    m, lo, hi = mean_ci(est_hp)
    m0, lo0, hi0 = mean_ci(est_no)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.plot(r, r, "k-", lw=1, label="ideal")
    ax.errorbar(r, m, yerr=[m - lo, hi - m], fmt="o", ms=4, capsize=2, label=f"with 15 kHz high-pass ({frames} frames)")
    ax.errorbar(r, m0, yerr=[m0 - lo0, hi0 - m0], fmt="x", ms=4, capsize=2, label="without: the coupling spur")
    ax.set_xlabel("range by tape measure (m)")
    ax.set_ylabel("range estimated with radar (m)")
    ax.set_title(f"std of the error {std:.3f} m (paper, measured: 0.31 m)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    claims = [
        Claim("with the high-pass every range is recovered", "good agreement (Fig. 17)",
              f"max |error| {np.max(np.abs(err)):.3f} m", bool(np.max(np.abs(err)) < 0.2)),
        Claim("standard deviation of the estimate", "0.31 m (measured)", f"{std:.3f} m (simulated)", None,
              "quoted, not asserted: the bench's spread comes from what the model leaves out (wall roughness, "
              "ground clutter, cable calibration, VCO nonlinearity)"),
        Claim("without the high-pass the spur is reported", "false estimation (Fig. 16a)",
              f"estimates {np.min(est_no):.2f}..{np.max(est_no):.2f} m", bool(np.all(est_no < 1.0))),
    ]
    notes = ["Range = mean of the up- and down-ramp beats, ML refinement, internal delay removed (calibrated out)."]
    cols = dict(range_true_m=r, range_est_m=m, range_est_ci_lo_m=lo, range_est_ci_hi_m=hi, error_m=m - r,
                range_est_no_highpass_m=m0)
    return FigureResult(cols, fig, claims, notes)


# --------------------------------------------------------------------------------------------------------
# Extension: Doppler from pitch (Mars paper eq. 11) with the project's signs (docs/conventions.md)
# --------------------------------------------------------------------------------------------------------

DOPPLER_ALTITUDE_M = 1000.0
DOPPLER_CRUISE_M_S = 100.0  # assumed horizontal cruise speed


@figure("ext_mars_doppler_pitch", "Doppler from pitch: triangle up/down vs up-ramp-only (sawtooth) ranging",
        "extends Mars paper eq. (11) and Sec. IV-E")
def ext_mars_doppler_pitch(ctx: FigureContext) -> FigureResult:
    rng = ctx.rng
    trials = ctx.trials_or(100)
    p = mars_params()
    pitch_deg = np.arange(-20.0, 20.0 + 1e-9, 1.0)
    psi = np.deg2rad(pitch_deg)
    # nose-up pitch tilts the body-fixed nadir beam forward, so the aircraft closes on what it sees: v_r > 0
    # (radar.frames.body_to_ned(0, psi, 0) turns body +z into (sin psi, 0, cos psi) in NED)
    v_r = DOPPLER_CRUISE_M_S * np.sin(psi)
    slant = DOPPLER_ALTITUDE_M / np.cos(psi)
    z = unit_iq(p, slant, n_ramps=2, radial_velocity_m_s=v_r)  # (P, 2, N)
    snr = 10.0
    ph = rng.uniform(0, 2 * np.pi, (pitch_deg.size, trials))
    up = add_noise(trials_real(z[:, 0], ph), snr, rng)
    down = add_noise(trials_real(z[:, 1], ph + 1.0), snr, rng)
    f1 = estimate_beats(up, p.sample_rate_hz)
    f2 = estimate_beats(down, p.sample_rate_hz)
    r_tri, v_est = triangle_range_velocity(f1, f2, p)
    r_up = p.range_from_beat_m(f1)
    fd_est = (f2 - f1) / 2
    fd_eq = p.doppler_hz(v_r)
    bias_cf = -v_r * p.carrier_hz / p.slope_hz_per_s
    alt = vertical_range_m(r_tri, psi[:, None])
    fd_m, fd_lo, fd_hi = mean_ci(fd_est)
    bias_m, bias_lo, bias_hi = mean_ci(r_up - slant[:, None])
    tri_bias = np.abs(r_tri.mean(axis=-1) - slant)
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6.5), sharex=True)
    a1.plot(pitch_deg, fd_eq / 1e3, "k-", lw=1, label="eq. (11) with eq. (6): 2 v_r f_c / c, v_r = v_h sin(psi)")
    a1.errorbar(pitch_deg, fd_m / 1e3, yerr=[(fd_m - fd_lo) / 1e3, (fd_hi - fd_m) / 1e3], fmt="o", ms=3,
                label="(f_b2 - f_b1)/2 from the synthesized ramps")
    a1.set_ylabel("Doppler f_d (kHz)")
    a1.legend(fontsize=8)
    a1.grid(alpha=0.3)
    a2.plot(pitch_deg, bias_cf, "k-", lw=1, label="closed form -v_r f_c / S")
    a2.errorbar(pitch_deg, bias_m, yerr=[bias_m - bias_lo, bias_hi - bias_m], fmt="o", ms=3,
                label="up-ramp-only (sawtooth) range error")
    a2.plot(pitch_deg, r_tri.mean(axis=-1) - slant, "s", ms=3, label="triangle (f_b1 + f_b2)/2 range error")
    a2.set_xlabel("pitch psi (deg), nose up > 0")
    a2.set_ylabel("range error (m)")
    a2.legend(fontsize=8)
    a2.grid(alpha=0.3)
    fig.suptitle(f"Table II sweep, altitude {DOPPLER_ALTITUDE_M:g} m, cruise {DOPPLER_CRUISE_M_S:g} m/s, SNR 10 dB")
    fd_err = float(np.max(np.abs(fd_m - fd_eq)))
    bias_err = float(np.max(np.abs(bias_m - bias_cf)))
    claims = [
        Claim("Doppler from pitch follows eq. (11) with the signs of docs/conventions.md", "f_d = 2 v f_0 / c (eq. 6)",
              f"max |mean - closed form| {fd_err:.1f} Hz (f_d at 20 deg {fd_eq[-1]:.0f} Hz)",
              bool(fd_err < 0.01 * np.max(np.abs(fd_eq)) + 5)),
        Claim("up-ramp-only range is biased by -v_r f_c / S", "(coupling; not in the paper)",
              f"max |bias - closed form| {bias_err:.2f} m (bias at 20 deg {bias_cf[-1]:.1f} m)",
              bool(bias_err < 0.5)),
        Claim("triangle averaging cancels the Doppler", "eq. (5)", f"max |range error| {tri_bias.max():.3f} m",
              bool(tri_bias.max() < 0.5)),
        Claim("slant correction R = R' cos(theta) gives the altitude", "R' = R sec(theta) (Fig. 13)",
              f"max |altitude error| {np.max(np.abs(alt.mean(axis=-1) - DOPPLER_ALTITUDE_M)):.3f} m",
              bool(np.max(np.abs(alt.mean(axis=-1) - DOPPLER_ALTITUDE_M)) < 0.5)),
    ]
    notes = [f"Assumed cruise speed {DOPPLER_CRUISE_M_S:g} m/s (the paper's v_c is not given); a single path along the "
             "boresight (nadir outside the 5.1 deg beam beyond 2.6 deg of pitch), 1024 samples per ramp at 400 kS/s, "
             f"{trials} trials per pitch at per-sample SNR 10 dB."]
    cols = dict(pitch_deg=pitch_deg, radial_velocity_m_s=v_r, f_d_closed_form_hz=fd_eq, f_d_est_hz=fd_m,
                f_d_ci_lo_hz=fd_lo, f_d_ci_hi_hz=fd_hi, slant_range_m=slant, range_triangle_m=r_tri.mean(axis=-1),
                range_upramp_m=r_up.mean(axis=-1), upramp_bias_closed_form_m=bias_cf, upramp_bias_m=bias_m,
                altitude_corrected_m=alt.mean(axis=-1), radial_velocity_est_m_s=v_est.mean(axis=-1))
    return FigureResult(cols, fig, claims, notes)
