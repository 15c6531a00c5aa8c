"""Single-antenna FM-CW detection: FFT beat estimation, level crossing, range and velocity from ramps.

Conventions (docs/conventions.md): SNR without a qualifier is the per-sample IF SNR, signal variance over
noise variance at the ADC (landing paper eq. 25); for a real tone A cos(.) in white noise of variance
sigma^2 it is A^2 / (2 sigma^2). Beats of real samples are >= 0; beats of complex (I/Q) samples are signed.

FFT detector (:mod:`radar.detection.fft` over :mod:`radar.detection.spectrum` and :mod:`radar.detection.refine`)
    :func:`estimate_beats` (batched over leading axes) and :func:`estimate_beat` (one 1-D signal):
    window by :func:`scipy.signal.get_window` name, zero padding, a peak search above a minimum beat (the
    minimum-range gate), then one of three refinements:

    - ``"none"``: the bin frequency k f_s / N_fft (the staircase of the landing paper's Fig. 5);
    - ``"three_bin"``: a three-bin interpolator on the complex spectrum (Jacobsen's estimator with
      Candan's bias correction for the unpadded boxcar; a Gaussian, log-magnitude parabola otherwise);
    - ``"ml"``: least squares over one bin around the three-bin estimate with the full real-signal model
      a cos(w n) + b sin(w n), so the negative-frequency image is modelled (for a real tone near DC or
      Nyquist the image biases the interpolators that treat the positive-frequency peak alone). For white
      Gaussian noise and the boxcar window it is the maximum-likelihood estimator and reaches the
      Cramer-Rao bound :func:`crb_real_tone_hz2` above the threshold SNR.

    :func:`spectrum_peaks` returns every peak (frequency, power) of one spectrum, for multipath.

Level crossing (:mod:`radar.detection.crossing`)
    :func:`level_crossing_beats`: a comparator with hysteresis (a Schmitt trigger at +/- h) feeding a
    counter over the time window; with a quadrature beat both I and Q are counted (four crossings per
    cycle instead of two). Landing paper Sec. II and Figs. 6-7, after Vidmar's altimeter.

Ramps (:mod:`radar.detection.ramps`)
    :func:`triangle_range_velocity` (f_b = (f_b1 + f_b2)/2, f_d = (f_b2 - f_b1)/2, the signs of
    docs/conventions.md) and :func:`sawtooth_range_m` with :func:`sawtooth_range_bias_m` (the range-Doppler
    coupling), and the slant-range correction :func:`vertical_range_m`.

False beat estimate (:mod:`radar.detection.bounds`, with the Cramer-Rao bound)
    :func:`false_beat_probability`: the closed-form probability that the FFT peak lies more than one bin
    from a real tone's frequency (Mars paper Fig. 9).
"""

from radar.detection.bounds import crb_real_tone_hz2, false_beat_probability, is_false_estimate
from radar.detection.crossing import count_crossings, level_crossing_beats
from radar.detection.fft import ML_HALF_BAND, REFINEMENTS, SpectrumPeaks, estimate_beat, estimate_beats, spectrum_peaks
from radar.detection.ramps import (
    boresight_tilt_rad,
    sawtooth_range_bias_m,
    sawtooth_range_m,
    triangle_range_velocity,
    vertical_range_m,
)
from radar.detection.spectrum import beat_spectrum, window_samples

__all__ = [
    "ML_HALF_BAND", "REFINEMENTS", "SpectrumPeaks", "beat_spectrum", "boresight_tilt_rad", "count_crossings",
    "crb_real_tone_hz2", "estimate_beat", "estimate_beats", "false_beat_probability", "is_false_estimate",
    "level_crossing_beats", "sawtooth_range_bias_m", "sawtooth_range_m", "spectrum_peaks",
    "triangle_range_velocity", "vertical_range_m", "window_samples",
]
