"""Beat (IF) signal synthesis from a :class:`radar.paths.PathSet`, exact and fast.

Signal model
------------
The transmitted phase, in cycles, is the integral of the piecewise-linear sweep (landing paper eq. 6):
within ramp ``i`` (start frequency ``f_i = params.ramp_start_hz(i)``, signed slope
``s_i = params.ramp_slope_hz_per_s(i)``, local time ``u`` from the ramp's start)
``Xi(t) = C_i + f_i u + s_i u^2 / 2``, with ``C_i - C_{i-1} = f_c T_r`` for both shapes. The mixer output
after the low-pass filter (eqs. 10-12) is kept as the complex IF

    IF(t) = sum_k a_k exp(j 2 pi phi_k(t)),   phi_k(t) = Xi(t) - Xi(t - tau_k(t)),

the transmit copy times the conjugate of the echo (``tx(t) conj(rx(t))``). A real-sampled IF is
``sqrt(2) Re IF(t)`` (variance sum |a_k|^2, the PathSet amplitude convention). The delay of path k evolves
linearly from the frame's reference time ``t0_s``: ``tau_k(t) = tau_k + tau_dot_k (t - t0_s)``, where
``tau_k`` is the PathSet delay plus ``params.installation_delay_s`` (cables and circuits). Paths of
target class ``"coupling"`` (the transmitter-to-receiver leak, :func:`radar.channel.coupling_paths`) carry
their total delay already and get no installation delay.

Ramp ``r`` of the returned array is the absolute ramp ``first_ramp + r`` and starts at
``t0_s + r T_r``; its samples are at ``params.sample_times_s`` from the ramp's start.

Beat phase within one ramp (derived from the definition above, both instants in the same ramp)
----------------------------------------------------------------------------------------------
With ``tau_r = tau_k + tau_dot_k r T_r`` the delay at the start of ramp r and ``tau = tau_r + tau_dot u``:

    phi(u) = [f_i tau_r - s_i tau_r^2 / 2] + [s_i tau_r (1 - tau_dot) + f_i tau_dot] u
             + [s_i tau_dot (1 - tau_dot / 2)] u^2,

exactly (a quadratic in u, no approximation once the delay is linear in time). The linear coefficient is the
beat: ``s_i tau + f_i tau_dot``; with ``f_d = -f_c tau_dot`` (closing: ``tau_dot < 0``, ``f_d > 0``) an up
ramp (``s_i = +S``) beats at ``f_b - f_d`` and a down ramp (``s_i = -S``) at ``-(f_b + f_d)``, the f_b1 and
f_b2 of docs/conventions.md. The Doppler part, ``f_i tau_dot`` plus the ``s tau_dot u`` of the quadratic
term, is ``tau_dot`` times the transmitted frequency at the sample, f_c at the centre of a ramp. Note the
sign of the ``tau_dot`` terms: the form sometimes quoted, ``(s tau - f_start tau_dot) u - s tau_dot u^2``,
has them the other way round, which would put a closing target's up-ramp beat above the static beat.

**Sign of the I/Q beat on down ramps**: negative (``-(f_b + f_d)``), as a quadrature mixer with this
``tx conj(rx)`` convention delivers it; an up-ramp beat is positive. Detectors take the magnitude on down
ramps (``|f_b2| = f_b + f_d``). Real sampling folds both to positive frequencies.

Blanking
--------
The first ``params.blanking_s`` of every ramp (the largest designed-for delay) is not sampled: every kept
sample has ``t - tau(t)`` in the same ramp, so the quadratic above is exact there. The exact method
nevertheless evaluates the sweep integral over ``[t - tau(t), t]`` across the ramp boundary (the previous
ramp's frequencies), so it stays right for a delay longer than the blanking; the fast method refuses such
paths (ConfigError) instead of getting them wrong.

Methods
-------
- ``"exact"``: the reference. For every path and sample, ``phi = int_{t-tau(t)}^{t} f_tx(t') dt'``
  evaluated in closed form piece by piece (the current and the previous ramp), in cycles, reduced mod 1,
  then summed: O(K N) per ramp, vectorized in chunks of paths.
- ``"fast"``: per element and ramp, the quadratic above about the window's centre ``u_c`` with
  ``u = u_c + m / f_s`` (m = -N/2 ... N/2 - 1): path k is a tone at ``x_k = 2 pi (c1 + 2 c2 u_c) / f_s`` with
  weight ``a_k exp(j 2 pi (c0 + c1 u_c + c2 u_c^2))`` times the chirp ``exp(j 2 pi Q_k mu^2)``,
  ``mu = m / (N/2)``, ``Q_k = c2 (N / 2 f_s)^2``. The chirp common to the element's paths, ``Q_0`` (the
  middle of their range), is a factor of the sum and multiplies the output sample by sample; the rest is
  centred on the middle of the window's ``mu^2`` range, ``exp(j 2 pi (Q_k - Q_0) mu^2) = exp(j pi (Q_k -
  Q_0)) exp(j 2 pi (Q_k - Q_0) nu)`` with ``nu = mu^2 - 1/2`` in [-1/2, 1/2]: the first factor goes into
  the path's weight, the second is expanded in its Taylor series ``sum_p (j 2 pi (Q_k - Q_0))^p nu^p / p!``
  with as many terms as needed for a truncation error below a tenth of the NUFFT tolerance (centred, the
  p-th term is 2^p times smaller than about ``mu^2 = 0``: a term fewer for a landing frame's spread of
  closing speeds; ``Q`` is ~1e-3 cycles for the landing and Mars settings and the spread about ``Q_0``
  smaller: 1-3 terms); every term is one type-1 NUFFT (finufft, all terms batched with ``n_trans``):
  O(K + N log N) per element and ramp.
- An optional LTI IF response ``H(f)`` (the receiver's high-pass) multiplies each path as a tone in steady
  state: at its beat at the window's centre (fast) or at each sample's instantaneous beat (exact); the two
  differ by |dH/df| times the beat's chirp over the window (a few Hz), ~1e-4 relative.

Precision
---------
Phases are computed in cycles in float64 and reduced mod 1 before multiplying by 2 pi: ``f_i tau`` is
~3e3 cycles at 4.3 GHz and 100 m and ~5e5 at 24 GHz and 3 km, so its absolute rounding error stays near
1e-10 cycles. The NUFFT tolerance (``nufft_eps``, default 1e-9) is relative to sum_k |a_k| of the element:
the fast method's RMS error per sample is at most about ``1.1 nufft_eps sum_k |a_k|`` (finufft's relative
l2 error and the Taylor remainder). ``max_error`` sets that bound instead, in sqrt(W), element by element:
:func:`radar.channel.receive` asks for a hundredth of the thermal noise's RMS per sample (an error 40 dB
below the noise), which is a far looser NUFFT tolerance than 1e-9 for any return the receiver can tell
from its noise.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import finufft
import numpy as np

from radar.errors import ConfigError
from radar.numeric import available_cores, cis
from radar.paths import PathSet, target_class_index
from radar.waveform import FMCWParams

_COUPLING = target_class_index("coupling")
_METHODS = ("fast", "exact")
_TAYLOR_SHARE = 0.1  # the Taylor remainder's share of the error budget, relative to the NUFFT tolerance
_TAYLOR_MAX_TERMS = 60
_EPS_RANGE = (1e-14, 1e-3)  # the per-element tolerances max_error may give (finufft's working range)
_EXACT_CHUNK = 1 << 22  # complex samples per chunk of the exact sum (64 MiB)
# Type-1 NUFFT plans and Taylor powers mu^(2p), fixed for a sample count and a term count, kept per thread
# (a finufft plan holds its points between setpts and execute, so threads must not share one).
_LOCAL = threading.local()


_THREADS: int | None = None  # None: the cores this process may run on, at most _MAX_THREADS
_MAX_THREADS = 4
_POOL: tuple[int, ThreadPoolExecutor] | None = None
_POOL_LOCK = threading.Lock()


def set_threads(n: int | None) -> int | None:
    """Threads for the fast synthesis's transforms (``None``: the cores this process may use, at most 4);
    returns the previous setting. Sweep workers, one process per core, set 1."""
    global _THREADS
    if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        raise ConfigError(f"threads: must be a positive integer or None, got {n!r}")
    previous, _THREADS = _THREADS, n
    return previous


def synthesis_threads() -> int:
    """The number of threads the fast synthesis's transforms use now."""
    if _THREADS is not None:
        return _THREADS
    return max(1, min(available_cores(), _MAX_THREADS))


def _pool(n_jobs: int) -> ThreadPoolExecutor | None:
    """The shared pool of transform threads, or None to run them in the caller's thread (one thread set,
    one job, or a call from a pool thread itself)."""
    global _POOL
    n = synthesis_threads()
    if n <= 1 or n_jobs <= 1 or getattr(_LOCAL, "in_pool", False):
        return None
    with _POOL_LOCK:
        if _POOL is None or _POOL[0] != n:
            if _POOL is not None:
                _POOL[1].shutdown(wait=False)
            _POOL = (n, ThreadPoolExecutor(n, thread_name_prefix="synthesis", initializer=_mark_pool_thread))
        return _POOL[1]


def _mark_pool_thread() -> None:
    _LOCAL.in_pool = True


def _nufft_plan(n_modes: int, n_trans: int, eps: float) -> finufft.Plan:
    """A type-1 plan (isign +1, one thread) for ``n_trans`` strength vectors onto ``n_modes`` modes."""
    plans = getattr(_LOCAL, "plans", None)
    if plans is None:
        plans = _LOCAL.plans = {}
    key = (n_modes, n_trans, eps)
    plan = plans.get(key)
    if plan is None:
        if len(plans) >= 32:
            plans.clear()
        # a fine grid of up to 2 x 16384 complex samples (512 KiB) stays in the core's cache while the points
        # are spread in their own order: sorting them first costs more than it saves, on a landing frame's
        # points and on random ones alike (measured with flightsim bench)
        plan = plans[key] = finufft.Plan(1, (n_modes,), n_trans=n_trans, eps=eps, isign=1, nthreads=1,
                                         spread_sort=0 if n_modes <= 16384 else 2, dtype="complex128")
    return plan


def _mu2(n: int) -> np.ndarray:
    """(n,) float: mu^2 of the fast synthesis's samples, mu = (m - N//2) / max(N//2, 1)."""
    half = n // 2
    return ((np.arange(n) - half) / max(half, 1)) ** 2


def _taylor_powers(n: int, n_terms: int) -> np.ndarray:
    """(n_terms, n) float: nu^p of the fast synthesis, nu = mu^2 - 1/2 (read-only)."""
    cache = getattr(_LOCAL, "powers", None)
    if cache is None:
        cache = _LOCAL.powers = {}
    key = (n, n_terms)
    powers = cache.get(key)
    if powers is None:
        nu = _mu2(n) - 0.5
        powers = nu[None, :] ** np.arange(n_terms)[:, None]
        powers.setflags(write=False)
        if len(cache) >= 64:
            cache.clear()
        cache[key] = powers
    return powers


_CIS_BITS = 12
_CIS_TABLE = cis(2.0 * np.pi * np.arange(1 << _CIS_BITS) / (1 << _CIS_BITS))


def _cis_cycles(phase: np.ndarray) -> np.ndarray:
    """exp(j 2 pi phase) for phases in cycles in [0, 1): a table of 4096 roots of unity times the
    exponential of the remainder (under 2 pi / 4096 rad) by its Taylor series to the 4th power, whose
    truncation error (theta^5 / 120 < 1e-16) is below float64 rounding: within 1e-15 of
    exp(2j pi phase), the rounding of 2 pi phase itself. Several times faster than a cosine and a sine
    per phase."""
    scaled = phase * float(1 << _CIS_BITS)
    idx = scaled.astype(np.int64)  # phases >= 0: truncation is the floor
    np.clip(idx, 0, (1 << _CIS_BITS) - 1, out=idx)
    theta = scaled - idx
    theta *= 2.0 * np.pi / (1 << _CIS_BITS)
    t2 = theta * theta
    re = t2 * (1.0 / 24.0)
    re -= 0.5
    re *= t2
    re += 1.0  # 1 - t^2/2 + t^4/24
    im = t2 * (-1.0 / 6.0)
    im += 1.0
    im *= theta  # t - t^3/6
    out = np.take(_CIS_TABLE, idx)
    rest = np.empty(phase.shape, dtype=np.complex128)
    rest.real = re
    rest.imag = im
    out *= rest
    return out


def _frac(x: np.ndarray) -> np.ndarray:
    """x mod 1 in [0, 1), cycles."""
    return x - np.floor(x)


def total_delays_s(params: FMCWParams, paths: PathSet) -> np.ndarray:
    """(K,) float, s: PathSet delay plus the installation delay (none for ``"coupling"`` paths)."""
    extra = np.where(paths.target_class == _COUPLING, 0.0, params.installation_delay_s)
    return paths.delay_s + extra


def ramp_coefficients(params: FMCWParams, ramp_index: int, tau_r: np.ndarray, tau_dot: np.ndarray):
    """Polynomial phase of each path within one ramp, in cycles: phi(u) = c0 + c1 u + c2 u^2.

    Parameters
    ----------
    params : FMCWParams
    ramp_index : int
        Absolute ramp index (sets the start frequency and the slope's sign).
    tau_r : (K,) float, s
        Total delay of each path at the ramp's start.
    tau_dot : (K,) float, s/s
        Delay rate.

    Returns
    -------
    c0 : (K,) float, cycles
    c1 : (K,) float, Hz
        Beat frequency at the ramp's start, ``s tau_r (1 - tau_dot) + f_start tau_dot``.
    c2 : (K,) float, Hz/s
        ``s tau_dot (1 - tau_dot/2)``.
    """
    f0 = params.ramp_start_hz(ramp_index)
    s = params.ramp_slope_hz_per_s(ramp_index)
    c0 = f0 * tau_r - 0.5 * s * tau_r * tau_r
    c1 = s * tau_r * (1.0 - tau_dot) + f0 * tau_dot
    c2 = s * tau_dot * (1.0 - 0.5 * tau_dot)
    return c0, c1, c2


def _check(params: FMCWParams, paths: PathSet, n_ramps: int, first_ramp: int, method: str) -> None:
    if not isinstance(params, FMCWParams):
        raise ConfigError(f"params: expected FMCWParams, got {type(params).__name__}")
    if not isinstance(paths, PathSet):
        raise ConfigError(f"paths: expected PathSet, got {type(paths).__name__}")
    if not isinstance(n_ramps, int | np.integer) or n_ramps < 1:
        raise ConfigError(f"n_ramps: must be a positive integer, got {n_ramps!r}")
    if not isinstance(first_ramp, int | np.integer) or first_ramp < 0:
        raise ConfigError(f"first_ramp: must be a non-negative integer, got {first_ramp!r}")
    if method not in _METHODS:
        raise ConfigError(f"method: must be one of {', '.join(_METHODS)}, got {method!r}")
    if paths.n_paths and not np.all(np.isfinite(paths.delay_rate)):
        raise ConfigError("delay_rate: must be finite")
    if paths.n_paths and np.any(np.abs(paths.delay_rate) >= 1e-3):
        raise ConfigError("delay_rate: |d tau/dt| >= 1e-3 (300 km/s): not a radar altimeter's geometry")


def _delay_span(params: FMCWParams, paths: PathSet, n_ramps: int, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smallest and largest total delay of each path over the sampled instants of the frame, s (``tau``: the
    paths' total delays, :func:`total_delays_s`)."""
    t_first = params.sample_times_s[0]
    t_last = (n_ramps - 1) * params.ramp_duration_s + params.sample_times_s[-1]
    a = tau + paths.delay_rate * t_first
    b = tau + paths.delay_rate * t_last
    return np.minimum(a, b), np.maximum(a, b)


def beat_signal(params: FMCWParams, paths: PathSet, *, n_ramps: int = 1, first_ramp: int = 0,
                t0_s: float = 0.0, method: str = "fast", nufft_eps: float = 1e-9, max_error: float | None = None,
                if_response: Callable[[np.ndarray], np.ndarray] | None = None,
                complex_if: bool = False) -> np.ndarray:
    """Noise-free beat signal of every receive element, ramp by ramp.

    Parameters
    ----------
    params : FMCWParams
        Sweep and sampling (start frequency and signed slope per ramp, blanking, sample instants).
    paths : PathSet
        Paths of the frame; delays at ``t0_s``; amplitudes in sqrt(W).
    n_ramps : int
        Number of consecutive ramps to synthesize.
    first_ramp : int
        Absolute index of the first ramp (even: an up ramp of a triangle).
    t0_s : float
        Start time of ramp ``first_ramp`` and the reference time of the PathSet's delays, s. The signal
        depends on time only through the delays, so it enters only as that reference.
    method : {"fast", "exact"}
        NUFFT synthesis or the O(K N) reference (module docstring).
    nufft_eps : float
        finufft tolerance of the fast method, relative to each element's sum_k |a_k|.
    max_error : float, optional
        Bound on the fast method's RMS error per complex IF sample, sqrt(W), for every element: it sets
        each element's tolerance to ``max_error / (1.1 sum_k |a_k|)`` rounded down to a power of ten (within
        1e-14 .. 1e-3) in place of ``nufft_eps``. Ignored by the exact method.
    if_response : callable, optional
        Linear time-invariant IF response ``H(f_hz) -> complex gain`` (e.g. the receiver's high-pass),
        applied to each path as a tone at its beat frequency (steady state; the chirp of the beat within
        a ramp, ``2 c2 u``, is a few Hz and ignored). ``H`` must be Hermitian (a real filter) so that a real
        IF is filtered consistently.
    complex_if : bool
        Return the complex IF even for real sampling (the receiver's impairments act on it before the real
        channel is taken).

    Returns
    -------
    (n_elements, n_ramps, n_samples) complex128 for ``params.sampling == "iq"``, float64 for ``"real"``
        IF samples in sqrt(W) (|.|^2 in W); real samples are ``sqrt(2) Re`` of the complex IF.
    """
    _check(params, paths, n_ramps, first_ramp, method)
    if not math.isfinite(t0_s):
        raise ConfigError(f"t0_s: must be finite, got {t0_s!r}")
    if not (isinstance(nufft_eps, float) and 1e-15 <= nufft_eps <= 1e-2):
        raise ConfigError(f"nufft_eps: must be a float in [1e-15, 1e-2], got {nufft_eps!r}")
    if max_error is not None and not (isinstance(max_error, float | int) and math.isfinite(max_error)
                                      and max_error > 0):
        raise ConfigError(f"max_error: must be a positive finite number (sqrt(W)), got {max_error!r}")
    n, n_el = params.n_samples, paths.n_elements
    out = np.zeros((n_el, n_ramps, n), dtype=np.complex128)
    if paths.n_paths:
        tau = total_delays_s(params, paths)
        lo, hi = _delay_span(params, paths, n_ramps, tau)
        if np.any(lo < 0):
            raise ConfigError("delay_rate: a path's delay becomes negative within the frame")
        if np.any(hi >= params.ramp_duration_s):
            raise ConfigError(
                f"delay_s: a path's delay ({hi.max():.6g} s) reaches a whole ramp "
                f"({params.ramp_duration_s:.6g} s) within the frame"
            )
        if method == "fast" and np.any(hi > params.sample_times_s[0]):
            raise ConfigError(
                f"delay_s: a path's delay ({hi.max():.6g} s) exceeds the blanking interval "
                f"({params.sample_times_s[0]:.6g} s) within the frame; raise max_range_m or use method='exact'"
            )
        tau_dot, amp, element = paths.delay_rate, paths.amplitude, paths.element
        if np.any(element[1:] < element[:-1]):
            # grouped element by element, stably: a radix sort of the element index as 16-bit integers (linear;
            # propagation's paths come scatterer by scatterer, each with its elements, so the order is far from
            # sorted; faster than a pass per element or a stable sort of the 64-bit index, measured with
            # flightsim bench)
            order = np.argsort(element.astype(np.int16 if n_el <= np.iinfo(np.int16).max else np.int64),
                               kind="stable")
            tau, tau_dot, amp = np.take(tau, order), np.take(tau_dot, order), np.take(amp, order)
            bounds = np.concatenate([[0], np.cumsum(np.bincount(element, minlength=n_el))])
        else:
            bounds = np.searchsorted(element, np.arange(n_el + 1))
        if method == "fast":
            _fast(out, params, tau, tau_dot, amp, bounds, first_ramp, nufft_eps, max_error, if_response)
        else:
            for e in range(n_el):
                sl = slice(bounds[e], bounds[e + 1])
                if sl.start < sl.stop:
                    out[e] = _exact_element(params, tau[sl], tau_dot[sl], amp[sl], n_ramps, first_ramp,
                                            if_response)
    if params.sampling == "real" and not complex_if:
        return np.sqrt(2.0) * out.real
    return out


def _taylor_terms(q_max: float, tol: float) -> int:
    """Terms p = 0..P-1 of exp(z), |z| <= 2 pi q_max, for a remainder below ``tol`` (relative)."""
    z = 2.0 * math.pi * q_max
    if z > 20.0:
        raise ConfigError(
            f"delay_rate: the paths' closing speeds differ too much for the fast synthesis's Taylor series (a "
            f"residual chirp of {q_max:.3g} cycles over the window); use method='exact'"
        )
    p, term = 1, z  # the remainder after P terms is at most z^P / P! e^z
    while term * math.exp(z) > tol and p < _TAYLOR_MAX_TERMS:
        p += 1
        term *= z / p
    return p


def _element_eps(totals: np.ndarray, nufft_eps: float, max_error: float | None) -> np.ndarray:
    """The NUFFT tolerance of each element from its sum_k |a_k| (``totals``): ``nufft_eps``, or the one that
    keeps its error below max_error (rounded down to a power of ten, so that the plans can be kept)."""
    totals = np.asarray(totals, dtype=float)
    if max_error is None:
        return np.full(totals.shape, nufft_eps)
    with np.errstate(divide="ignore"):
        eps = max_error / ((1.0 + _TAYLOR_SHARE) * totals)
        eps = np.where(totals > 0, 10.0 ** np.floor(np.log10(eps)), _EPS_RANGE[1])
    return np.clip(eps, _EPS_RANGE[0], _EPS_RANGE[1])


def _fast(out, params, tau, tau_dot, amp, bounds, first_ramp, nufft_eps, max_error, if_response) -> None:
    """Fill ``out`` (n_elements, n_ramps, N) by type-1 NUFFTs (module docstring).

    Everything but the transforms is done for all paths at once, ramp by ramp: the tones, the weights and
    their Taylor terms, each element's shared chirp, tolerance and term count (reductions over the
    element's slice); then one transform per element and ramp with its Taylor terms batched, spread over
    :func:`set_threads` threads (finufft releases the GIL; each transform has its own output, so the samples
    do not depend on the thread count); then the terms are summed and the shared chirps applied for all
    elements at once."""
    _, n_ramps, n = out.shape
    fs = params.sample_rate_hz
    half = n // 2  # finufft's mode order for modeord=0: m = -N//2 .. N - 1 - N//2
    u_c = params.blanking_s + half / fs
    live = np.flatnonzero(bounds[1:] > bounds[:-1])  # elements with paths
    starts, counts = bounds[live], np.diff(bounds)[live]
    # each element's sum_k |a_k|, which sets its tolerance: the same on every ramp unless the IF response
    # weighs the paths by their beats (|w| = |a| |H(f)|, the phasor being of modulus 1)
    abs_total = np.add.reduceat(np.abs(amp), starts) if if_response is None else None
    jobs = []
    q0 = np.zeros((n_ramps, len(live)))
    for r in range(n_ramps):
        tau_r = tau + tau_dot * (r * params.ramp_duration_s)
        c0, c1, c2 = ramp_coefficients(params, first_ramp + r, tau_r, tau_dot)
        f_c = c1 + 2.0 * c2 * u_c  # Hz at the window centre
        q = c2 * (half / fs) ** 2  # cycles at mu = +-1
        # per element: the chirp its paths share (the middle of their range), its tolerance and Taylor terms
        q_hi, q_lo = np.maximum.reduceat(q, starts), np.minimum.reduceat(q, starts)
        q0[r] = 0.5 * (q_hi + q_lo)
        dq = q - np.repeat(q0[r], counts)  # each path's own chirp, cycles at mu = +-1
        # the weight at the window's centre, with the own chirp's value at nu = 0 (mu^2 = 1/2)
        phase0 = _frac(_frac(c0) + _frac(c1 * u_c) + c2 * u_c * u_c + 0.5 * dq)
        x = 2.0 * np.pi * (_frac(f_c / fs + 0.5) - 0.5)
        w = _cis_cycles(phase0)
        w *= amp
        if if_response is not None:
            w *= np.asarray(if_response(f_c), dtype=np.complex128)
        totals = abs_total if abs_total is not None else np.add.reduceat(np.abs(w), starts)
        eps = _element_eps(totals, nufft_eps, max_error)
        # the residual exp(j 2 pi dq nu), |nu| <= 1/2: at most half the spread of the chirps in cycles
        half_spread = 0.25 * (q_hi - q_lo)
        n_terms = [_taylor_terms(float(z), _TAYLOR_SHARE * e) for z, e in zip(half_spread, eps, strict=True)]
        terms = np.empty((max(n_terms), len(w)), dtype=np.complex128)
        terms[0] = w
        if len(terms) > 1:
            z = 2j * np.pi * dq
            for p in range(1, len(terms)):
                np.multiply(terms[p - 1], z, out=terms[p])
                terms[p] *= 1.0 / p
        for i, e in enumerate(live):
            sl = slice(bounds[e], bounds[e + 1])
            jobs.append((i, r, n_terms[i], float(eps[i]), x[sl], terms[: n_terms[i], sl]))

    def transform(job):
        _, _, n_terms_k, eps_k, xe, we = job
        plan = _nufft_plan(n, n_terms_k, eps_k)
        plan.setpts(xe)
        return plan.execute(np.ascontiguousarray(we) if n_terms_k > 1 else np.ascontiguousarray(we[0]))

    pool = _pool(len(jobs))
    results = list(pool.map(transform, jobs)) if pool is not None else [transform(job) for job in jobs]
    for (i, r, n_terms_k, _, _, _), f in zip(jobs, results, strict=True):
        out[live[i], r] = f if n_terms_k == 1 else np.einsum("pn,pn->n", f, _taylor_powers(n, n_terms_k))
    chirped = q0 != 0.0
    if np.any(chirped):
        mu2 = _mu2(n)
        rr, ii = np.nonzero(chirped)
        out[live[ii], rr] *= cis(2.0 * np.pi * q0[rr, ii][:, None] * mu2[None, :])


def sweep_phase_integral_cycles(params: FMCWParams, ramp_index: int, u_s: np.ndarray,
                                tau_s: np.ndarray) -> np.ndarray:
    """Integral of the transmitted frequency over [t - tau, t], cycles (landing paper eq. 6 differenced).

    Parameters
    ----------
    ramp_index : int
        Absolute ramp holding t.
    u_s : array, s
        Time of t from the ramp's start, 0 <= u < T_r.
    tau_s : array broadcastable with ``u_s``, s
        Delay, 0 <= tau < T_r; the part beyond u lies in the previous ramp.

    Returns
    -------
    array, cycles
        ``L1 (f_i + s_i (u - L1/2)) + L2 (f_{i-1} + s_{i-1} (T_r - L2/2))``, ``L1 = min(tau, u)``,
        ``L2 = tau - L1``: the exact area under the piecewise-linear sweep (midpoint rule is exact).
    """
    f0, s = params.ramp_start_hz(ramp_index), params.ramp_slope_hz_per_s(ramp_index)
    f0p, sp = params.ramp_start_hz(ramp_index - 1), params.ramp_slope_hz_per_s(ramp_index - 1)
    l1 = np.minimum(tau_s, u_s)
    l2 = tau_s - l1
    return l1 * (f0 + s * (u_s - 0.5 * l1)) + l2 * (f0p + sp * (params.ramp_duration_s - 0.5 * l2))


def _exact_element(params, tau, tau_dot, amp, n_ramps, first_ramp, if_response) -> np.ndarray:
    """(n_ramps, N) complex: one element's IF summed path by path from the exact phase."""
    n = params.n_samples
    u = params.sample_times_s
    out = np.zeros((n_ramps, n), dtype=np.complex128)
    chunk = max(1, _EXACT_CHUNK // n)
    for r in range(n_ramps):
        idx = first_ramp + r
        s, f0 = params.ramp_slope_hz_per_s(idx), params.ramp_start_hz(idx)
        for k0 in range(0, tau.size, chunk):
            sl = slice(k0, k0 + chunk)
            td = tau_dot[sl, None]
            tau_t = tau[sl, None] + td * (r * params.ramp_duration_s + u[None, :])  # (k, N)
            phi = _frac(sweep_phase_integral_cycles(params, idx, u[None, :], tau_t))
            a = amp[sl, None]
            if if_response is not None:
                # instantaneous beat d(phi)/dt = s tau(t) + (f0 + s (u - tau(t))) tau_dot (same ramp)
                f_inst = s * tau_t + (f0 + s * (u[None, :] - tau_t)) * td
                a = a * np.asarray(if_response(f_inst), dtype=np.complex128)
            out[r] += np.sum(a * np.exp(2j * np.pi * phi), axis=0)
    return out
