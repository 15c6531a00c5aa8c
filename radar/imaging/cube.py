"""The range cube: a windowed, zero-padded range FFT of every element's beat signal on every ramp (landing
paper Fig. 14's Chebyshev-windowed FFT), and the window's range response.

:func:`range_cube` turns the beat samples (elements, ramps, samples) = (M, R, N) of a frame into a
:class:`RangeCube` whose spectra are (elements, ramps, bins) = (M, R, F) complex over the kept range bins
(one-way range in metres, the installation delay removed). Per range bin the column across elements is the
spatial snapshot (the ramps are its snapshots). The cube carries its window's power response to a point
scatterer against range offset (metres, peak 1) and its -3 dB width, the kernel every return fit and the
plane models use; each window ("chebyshev", "hann", "rect") and its kernel are computed once per window,
sample count and sidelobe level and kept read-only.

Phase convention (as in :mod:`radar.array`): the complex IF of a path with delay tau on a ramp starting at
f_0 with signed slope s is a exp(j 2 pi (f_0 tau + s tau t - s tau^2 / 2)), t from the ramp start. On an up
ramp the range FFT puts it at +s tau; on a down ramp of I/Q samples at -|s| tau, whose spectrum is read
mirrored; on a down ramp of real samples the positive-frequency image carries the conjugate phase and is
conjugated. The spatial phase of a bin is 2 pi tau f(t_c), f(t_c) the instantaneous transmitted frequency
at the window's centre; :func:`range_cube` records it as the cube's ``carrier_hz`` (f_c when the window
spans the ramp).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.signal import windows

from radar.errors import ConfigError
from radar.waveform import FMCWParams


@dataclass(frozen=True)
class RangeCube:
    """Range spectra of every element and ramp.

    Attributes
    ----------
    spectra : (M, R, F) complex
        Windowed FFT of each element's beat signal, per ramp, over the kept range bins.
    range_m : (F,) float, metres
        One-way range of each bin (installation delay removed).
    carrier_hz : float
        Instantaneous frequency at the window centre, averaged over the ramps used: the frequency the
        spatial phases belong to, Hz.
    kernel_width_m : float
        Half-power (-3 dB) width of the window's range response, metres.
    bin_m : float
        Range step between bins (after zero padding), metres.
    kernel_offset_m, kernel_power : (L,) float each
        The window's power response to a point scatterer against range offset (peak 1), finely sampled:
        the expected profile of a point is A K(r - r0), of a uniform surface starting at r0 the
        cumulative A C(r - r0).
    ramp_sign : (R,) int
        +1 for up ramps, -1 for down ramps.
    beat_hz_per_m : float
        2 S / c, Hz per metre of range (to turn a range offset into a beat, e.g. a Doppler shift).
    """

    spectra: np.ndarray
    range_m: np.ndarray
    carrier_hz: float
    kernel_width_m: float
    bin_m: float
    kernel_offset_m: np.ndarray = None
    kernel_power: np.ndarray = None
    ramp_sign: np.ndarray = None
    beat_hz_per_m: float = float("nan")

    @property
    def kernel(self):
        return (self.kernel_offset_m, self.kernel_power)

    def ramp_mean_total_power(self, ramps=None) -> np.ndarray:
        """(F,) float: mean over the ramps (all, or the (R,) bool ``ramps``) of sum over elements of |x|^2.

        The denominator of every beam's rho (:func:`radar.imaging.beams.beam_profiles`); the same for all
        beams of a cube, so it is kept on the cube after the first call (the spectra are not to be modified
        in place).
        """
        key = None if ramps is None else np.asarray(ramps, dtype=bool).tobytes()
        cache = self.__dict__.get("_total_power_cache")
        if cache is None:
            cache = {}
            object.__setattr__(self, "_total_power_cache", cache)
        total = cache.get(key)
        if total is None:
            spectra = self.spectra if ramps is None else self.spectra[:, np.asarray(ramps, dtype=bool)]
            total = np.mean(np.sum(np.abs(spectra) ** 2, axis=0), axis=0)
            total.setflags(write=False)
            cache[key] = total
        return total

    @property
    def n_elements(self) -> int:
        return int(self.spectra.shape[0])

    def element_power(self) -> np.ndarray:
        """(F,) float: power per bin averaged over elements and ramps."""
        return np.mean(np.abs(self.spectra) ** 2, axis=(0, 1))

    def snapshots(self, bin_index: int, half_width: int = 1) -> np.ndarray:
        """Spatial snapshots of bins bin_index +/- half_width over all ramps: (M, R (2 hw + 1)) complex."""
        lo = max(0, bin_index - half_width)
        hi = min(self.spectra.shape[2], bin_index + half_width + 1)
        s = self.spectra[:, :, lo:hi]
        return s.reshape(s.shape[0], -1)


def _window(name: str, n: int, sidelobe_db: float) -> np.ndarray:
    if name == "chebyshev":
        return windows.chebwin(n, at=sidelobe_db, sym=False)
    if name == "hann":
        return windows.hann(n, sym=False)
    if name == "rect":
        return np.ones(n)
    raise ConfigError(f"window: must be 'chebyshev', 'hann' or 'rect', got {name!r}")


@lru_cache(maxsize=16)
def _window_kernel(name: str, n: int, sidelobe_db: float) -> tuple[np.ndarray, float, np.ndarray]:
    """The range FFT's window and its power kernel, fixed per (window, samples, sidelobe level).

    Returns
    -------
    w : (n,) float, the window normalized to unit sum; half_bins : float, the -3 dB half width of its
    response in FFT bins; big : (64 n,) float, |W(f)|^2 / |W(0)|^2 on a 64-fold zero-padded grid,
    fftshifted (both arrays read-only).
    """
    w = _window(name, n, sidelobe_db)
    w = w / w.sum()
    big = np.abs(np.fft.fft(w, 64 * n)) ** 2
    big /= big[0]
    half_bins = np.argmax(big < 0.5) / 64.0
    big = np.fft.fftshift(big)
    w.setflags(write=False)
    big.setflags(write=False)
    return w, half_bins, big


@lru_cache(maxsize=16)
def _kernel_samples(name: str, n: int, sidelobe_db: float, bin_range_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The cube's fine kernel: offsets (metres) within 8 kernel widths and the power there (read-only),
    fixed per (window, samples, sidelobe level, FFT bin range)."""
    _, half_bins, big = _window_kernel(name, n, sidelobe_db)
    kernel_m = 2 * half_bins * bin_range_m
    offs = (np.arange(64 * n) - 32 * n) / 64.0 * bin_range_m
    keep = np.abs(offs) <= 8 * kernel_m
    offs, power = offs[keep], big[keep]
    offs.setflags(write=False)
    power.setflags(write=False)
    return offs, power


def range_cube(if_samples, params: FMCWParams, window: str = "chebyshev", sidelobe_db: float = 80.0,
               oversample: int = 8, max_range_m: float | None = None, first_ramp_index: int = 0) -> RangeCube:
    """Range FFT per element and ramp (landing paper Fig. 14's Chebyshev-windowed FFT, zero padded).

    Parameters
    ----------
    if_samples : (M, R, N) float or complex
        Beat samples of M elements over R consecutive ramps (ramp r has index first_ramp_index + r).
    params : FMCWParams
    window : {"chebyshev", "hann", "rect"}
    sidelobe_db : float
        Chebyshev sidelobe level, dB.
    oversample : int
        Zero-padding factor of the FFT.
    max_range_m : float, optional
        Keep bins up to this range (default: the params' design range).
    first_ramp_index : int

    Returns
    -------
    RangeCube
    """
    x = np.asarray(if_samples)
    if x.ndim != 3 or x.shape[2] != params.n_samples:
        raise ConfigError(f"if_samples: shape {x.shape}, expected (elements, ramps, {params.n_samples})")
    if not (isinstance(oversample, int) and oversample >= 1):
        raise ConfigError(f"oversample: must be a positive integer, got {oversample!r}")
    n = params.n_samples
    w, half_bins, _ = _window_kernel(window, n, float(sidelobe_db))
    nfft = oversample * n
    ramps = first_ramp_index + np.arange(x.shape[1])
    down = np.array([params.ramp_slope_hz_per_s(int(i)) < 0 for i in ramps])
    complex_if = np.iscomplexobj(x) or params.sampling == "iq"
    freqs = np.fft.fftfreq(nfft, 1.0 / params.sample_rate_hz)
    if complex_if:
        spec = np.fft.fft(x * w, n=nfft, axis=-1)
        if np.any(down):
            mirrored = np.roll(spec[..., ::-1], 1, axis=-1)  # X(-f)
            spec = np.where(down[None, :, None], mirrored, spec)
    else:  # a real IF: its non-negative frequencies (the only ones kept) from the real FFT, half the work
        spec = np.fft.rfft(x * w, n=nfft, axis=-1)
    keep = freqs >= 0
    freqs = freqs[keep]
    rng_m = params.range_from_beat_m(freqs)
    limit = params.max_range_m if max_range_m is None else max_range_m
    if limit is None:
        limit = params.max_unambiguous_range_m
    sel = (rng_m >= 0) & (rng_m <= limit)
    # the kept bins in one gather; a real IF's down ramps are conjugated there (X(-f) = conj X(f)), on the
    # kept bins only
    spec = np.take(spec, np.flatnonzero(keep)[sel], axis=-1)
    if np.any(down) and not complex_if:
        spec[:, down] = spec[:, down].conj()
    t_c = params.blanking_s + (n - 1) / (2 * params.sample_rate_hz)
    f_c = np.mean([params.ramp_start_hz(int(i)) + params.ramp_slope_hz_per_s(int(i)) * t_c for i in ramps])
    # -3 dB width of the window's response, from its own zero-padded transform (_window_kernel)
    kernel_m = 2 * half_bins * params.fft_bin_range_m
    offs, k_power = _kernel_samples(window, n, float(sidelobe_db), float(params.fft_bin_range_m))
    return RangeCube(spec, rng_m[sel], float(f_c), float(kernel_m),
                     float(params.fft_bin_range_m / oversample), offs, k_power,
                     np.where(down, -1, 1), float(params.beat_hz_per_m))


__all__ = ["RangeCube", "range_cube"]
