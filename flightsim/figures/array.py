"""Figures of the landing paper's antenna array (Sec. IV, Figs. 16-17), and the array view of Fig. 14."""

from __future__ import annotations

import numpy as np

from flightsim.figures import Claim, FigureContext, FigureResult, figure

FIG16_SNAPSHOTS = 100
FIG16_SNR_DB = np.arange(-10.0, 30.01, 2.5)


def _rmse_ci(sq_err: np.ndarray, axis: int = -1):
    """RMSE and its 95 % confidence interval from squared errors (normal approximation on the mean)."""
    n = sq_err.shape[axis]
    mean = sq_err.mean(axis=axis)
    half = 1.96 * sq_err.std(axis=axis, ddof=1) / np.sqrt(n)
    return np.sqrt(mean), np.sqrt(np.clip(mean - half, 0, None)), np.sqrt(mean + half)


@figure("landing_fig16", "DOA error vs SNR, 2 receiving antennas, with the CRB",
        "landing paper Fig. 16")
def landing_fig16(ctx: FigureContext) -> FigureResult:
    import matplotlib.pyplot as plt

    import radar.doa as doa
    from radar.array import ULA
    from radar.doa.simulate import ula_snapshots

    trials = ctx.trials_or(500)
    rng = ctx.rng
    ula = ULA(2)
    snr = FIG16_SNR_DB
    theta = rng.uniform(-np.pi / 6, np.pi / 6, (snr.size, trials, 1))
    rows = {k: [] for k in ("music", "esprit", "crb")}
    ci = []
    for i, s in enumerate(snr):  # one batch of all trials per SNR
        x = ula_snapshots(ula, theta[i], FIG16_SNAPSHOTS, s, rng)
        e_m = (doa.music(x, ula, 1) - theta[i])[:, 0] ** 2
        e_e = (doa.esprit(x, ula, 1) - theta[i])[:, 0] ** 2
        crb = doa.crb_stochastic(ula, theta[i], 10 ** (s / 10), 1.0, FIG16_SNAPSHOTS)[..., 0, 0]
        r, lo, hi = _rmse_ci(e_m)
        rows["music"].append(r)
        rows["esprit"].append(np.sqrt(e_e.mean()))
        rows["crb"].append(np.sqrt(crb.mean()))
        ci.append((lo, hi))
    deg = np.degrees
    music = deg(np.array(rows["music"]))
    esprit = deg(np.array(rows["esprit"]))
    crb = deg(np.array(rows["crb"]))
    lo, hi = (deg(np.array(c)) for c in zip(*ci, strict=True))

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.fill_between(snr, lo, hi, alpha=0.3, label="MUSIC 95 % CI")
    ax.semilogy(snr, music, "o-", label="MUSIC (Monte Carlo)")
    ax.semilogy(snr, esprit, "s--", ms=4, label="ESPRIT (Monte Carlo)")
    ax.semilogy(snr, crb, "k-", label="sqrt(CRB$_{sto}$)")
    ax.set_xlabel("element SNR, dB")
    ax.set_ylabel("RMS DOA error, deg")
    ax.set_title(f"2 antennas at lambda/2, {FIG16_SNAPSHOTS} snapshots, {trials} trials per point")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()

    high = snr >= 10
    ratio = float(np.max(music[high] / crb[high]))
    claims = [
        Claim("DOA error falls as SNR rises (2 antennas)", "qualitative, Fig. 16",
              f"{music[0]:.3g} deg at {snr[0]:g} dB -> {music[-1]:.3g} deg at {snr[-1]:g} dB",
              bool(music[-1] < music[0] / 10)),
        Claim("MUSIC RMSE within 1.2 x sqrt(CRB_sto) at SNR >= 10 dB", "(our bar; not in the paper)",
              f"max ratio {ratio:.3f}", ratio <= 1.2),
    ]
    notes = ["The paper gives neither its snapshot count nor its source angles: here "
             f"{FIG16_SNAPSHOTS} snapshots and theta uniform in +/-30 deg, one uncorrelated source."]
    cols = {"snr_db": snr, "music_rmse_deg": music, "music_ci_low_deg": lo, "music_ci_high_deg": hi,
            "esprit_rmse_deg": esprit, "crb_sto_deg": crb}
    return FigureResult(cols, fig, claims, notes)


def brute_force_beamwidth_rad(n_elements: int, level_db: float = -4.0, step_rad: float = 5e-6) -> float:
    """-level dB width of a broadside lambda/2 ULA from the array factor summed element by element on a
    dense grid (linear interpolation of the crossing); the independent check of ULA.beamwidth_rad."""
    n = np.arange(n_elements) - (n_elements - 1) / 2
    t = np.arange(0.0, min(np.pi / 2, 4.0 / n_elements), step_rad)
    af = np.abs(np.exp(-1j * np.pi * np.sin(t)[:, None] * n).sum(axis=1) / n_elements) ** 2
    p = 10 * np.log10(af)
    i = int(np.nonzero(p < level_db)[0][0])
    return float(2 * (t[i - 1] + (level_db - p[i - 1]) / (p[i] - p[i - 1]) * step_rad))


@figure("landing_fig17", "-4 dB beamwidth vs number of antennas, with the exact array factor",
        "landing paper Fig. 17")
def landing_fig17(ctx: FigureContext) -> FigureResult:
    import matplotlib.pyplot as plt

    from radar.array import ULA

    n = np.arange(2, 33)
    bw = np.array([ULA(int(m)).beamwidth_rad(-4.0) for m in n])
    exact = np.array([brute_force_beamwidth_rad(int(m), -4.0) for m in n])
    approx = 2 * np.arcsin(np.clip(1.0185 / n, -1, 1))  # small-angle -4 dB width ~ 1.02 lambda / (M Delta)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(n, exact, "k-", lw=3, alpha=0.4, label="array factor, summed element by element")
    ax.plot(n, bw, "o", ms=4, label="ULA.beamwidth_rad(-4 dB)")
    ax.plot(n, approx, ":", label="2 asin(1.02 / M)")
    ax.set_xlabel("number of antennas M (lambda/2 ULA, broadside)")
    ax.set_ylabel("-4 dB beamwidth, rad")
    ax.grid(True, alpha=0.3)
    ax.legend()
    err = float(np.max(np.abs(bw - exact)))
    claims = [
        Claim("beamwidth narrows as the array grows", "qualitative, Fig. 17",
              f"{bw[0]:.3f} rad (2) -> {bw[-1]:.4f} rad (32)", bool(np.all(np.diff(bw) < 0))),
        Claim("-4 dB beamwidth equals the exact array factor's, 2 to 32 elements", "(our check)",
              f"max difference {err:.2e} rad", err < 1e-6),
    ]
    cols = {"n_antennas": n, "beamwidth_4db_rad": bw, "array_factor_4db_rad": exact,
            "approx_4db_rad": approx}
    return FigureResult(cols, fig, claims, [])


@figure("ext_landing_fig14_array", "The Fig. 12/14 geometry separated by direction with a 3 x 3 array",
        "extends landing paper Figs. 12 and 14")
def ext_landing_fig14_array(ctx: FigureContext) -> FigureResult:
    import matplotlib.pyplot as plt

    from radar import imaging as im
    from radar.array import URA
    from radar.doa.simulate import complex_normal
    from radar.synthesis import beat_signal
    from radar.waveform import FMCWParams

    params = FMCWParams(4.3e9, 200e6, 300.0, 50e3, shape="triangle", sampling="iq", max_range_m=30.0)
    ura = URA(3, 3)
    rng = ctx.rng
    paths, dirs = im.fig12_paths(ura, rng)
    clean = beat_signal(params, paths, n_ramps=4)
    cube = im.range_cube(clean + complex_normal(rng, clean.shape), params)  # unit per-sample noise
    single = im.single_antenna_range(cube)
    alt = im.array_altitude(cube, ura)
    ret = im.discrete_returns(cube, ura)
    power, _ = im.beam_profiles(cube, ura, dirs)  # beams at the LOS and at each NLOS direction
    elem = np.mean(np.abs(cube.spectra[0]) ** 2, axis=0)
    ref = elem.max()
    sel = cube.range_m <= 15.0
    r = cube.range_m[sel]

    def db(v):
        return 10 * np.log10(np.maximum(v[sel], 1e-30) / ref)

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    ax1.plot(r, db(elem), "k-", label="single antenna (element 1)")
    labels = ("beam at the LOS (nadir)", "beam at NLOS$_1$", "beam at NLOS$_2$")
    for k in range(3):
        ax1.plot(r, db(power[k]), label=labels[k])
    for rr in im.FIG12_RANGES_M:
        ax1.axvline(rr, color="0.7", lw=0.8, ls=":")
    ax1.set_xlabel("range, m")
    ax1.set_ylabel("power, dB (single antenna peak = 0)")
    ax1.set_ylim(-90, 15)
    ax1.legend(fontsize=8)
    ax1.set_title("Fig. 14's spectrum, then separated by steering")
    u_true, v_true = dirs[:, 0], dirs[:, 1]
    ax2.plot(u_true, v_true, "o", mfc="none", ms=14, color="0.5", label="true directions")
    colors = {"ground": "tab:green", "obstacle": "tab:red"}
    for i in range(ret.range_m.size):
        name = ret.class_names[i]
        ax2.plot(ret.direction_body[i, 0], ret.direction_body[i, 1], "x", color=colors[name], ms=9)
        ax2.annotate(f"{name}, {ret.range_m[i]:.2f} m", ret.direction_body[i, :2], textcoords="offset points",
                     xytext=(6, 6), fontsize=8)
    t = np.linspace(0, 2 * np.pi, 200)
    ax2.plot(np.cos(t), np.sin(t), "k-", lw=0.5)
    ax2.set_aspect("equal")
    ax2.set_xlabel("u = d$_x$ (forward)")
    ax2.set_ylabel("v = d$_y$ (right)")
    ax2.set_title("discrete returns by 2-D MUSIC (near-field polished)")
    ax2.legend(fontsize=8, loc="lower left")

    errs = []
    for i in range(ret.range_m.size):
        errs.append(float(np.degrees(np.min(np.arccos(np.clip(dirs @ ret.direction_body[i], -1, 1))))))
    obstacles = [i for i in range(ret.range_m.size) if ret.class_names[i] == "obstacle"]
    claims = [
        Claim("the single antenna reports the nearest obstacle (NLOS_1), not the ground", "Fig. 14: 2 m",
              f"{single:.3f} m", abs(single - 2.0) < 0.1),
        Claim("the array altimeter reports the ground below", "LOS path 10 m",
              f"{alt.altitude_m:.3f} m", abs(alt.altitude_m - 10.0) < 0.1),
        Claim("obstacle directions within 1 deg", "(our bar)",
              f"{len(obstacles)} obstacles, max error {max((errs[i] for i in obstacles), default=np.nan):.3f} deg",
              len(obstacles) == 2 and max(errs[i] for i in obstacles) < 1.0),
    ]
    notes = [
        "Paths built analytically (point scatterers, exact per-element geometry), beat signals from "
        "radar.synthesis.beat_signal plus unit white noise; I/Q samples, 4 ramps, Chebyshev 80 dB window; "
        "per-sample SNR of LOS, NLOS_1, NLOS_2: "
        f"{', '.join(f'{s:g}' for s in im.FIG12_SNR_DB)} dB.",
        f"Obstacle directions are placed by us (Fig. 12 gives none): "
        f"{', '.join(f'az {a:g} deg, el {e:g} deg' for a, e in im.FIG12_AZEL_DEG[1:])}.",
    ]
    cols = {"range_m": r, "single_antenna_db": db(elem), "beam_los_db": db(power[0]),
            "beam_nlos1_db": db(power[1]), "beam_nlos2_db": db(power[2])}
    return FigureResult(cols, fig, claims, notes)
