"""Adaptive nulling of the array's beams: MVDR and LCMV weights from the frame's interference-plus-noise
covariance, for a plane-wave interferer (another radar, a CW emitter) arriving off nadir.

- :func:`interference_covariance` -> :class:`AdaptiveBeamformer`: the sample covariance of the range cube's
  spatial snapshots (its columns across elements, every ramp) over the *training bins*, diagonally loaded.
- :meth:`AdaptiveBeamformer.weights`: (G, M) weights for G look directions, handed to
  :func:`radar.imaging.beam_profiles` (``beamformer=``) in place of the conventional steered beam.

Training bins: the half of the range bins where the conventional beam steered along the look direction
(nadir) has the lowest directivity ratio rho (its power over the power all elements receive in the bin,
:func:`radar.imaging.beam_profiles`; ``TRAINING_QUANTILE``): the bins whose power does not come from the
look direction. An interferer fills the range bins: a CW emitter or another FM-CW radar of a different slope
dechirps to a chirp across the IF band, a chirp crossing to a burst short in time, and both spread over the
range spectrum, though not evenly (a chirp's spectrum follows the window over the sweep). The ground return
fills the bins from the altitude on and arrives through the beam (rho of the main lobe), the interferer
through its sidelobes (rho of the sidelobe level), the noise evenly (rho about 1 / M): the bins of low rho
are those of interference and noise without the ground, before the first return and beyond the far edge,
and the interference-heaviest among them. The ground is kept out of the covariance because an MVDR beam
trained on its own look direction's signal cancels that signal as soon as the steering is off by a little
(the attitude estimate's 0.5 deg of noise and bias, a return spread over a disc of directions about nadir)
and spends its degrees of freedom on the ground's own spread. Measured on a 3 x 3 URA over flat ground at
60 m, a 30 dB interferer 72 deg off nadir at twelve azimuths (10 dB of loading): trained on the half of the
bins of lowest rho, the interferer lost 23-50 dB against the conventional beam wherever that beam left it
above the noise; on the quarter of the bins of lowest power in the nadir beam, 5-23 dB (those are the bins
where the chirp's spectrum is weakest, which hold little interference); on every bin, or on the half of
lowest total power, 3-6 dB at 29 deg of azimuth (the ground's eigenvalues, up to 15 dB above the noise,
took the degrees of freedom).

Diagonal loading: ``loading_db`` above the noise power per element, estimated as the smallest eigenvalue of
the training covariance (an M-element array under fewer than M interferers has at least one eigenvalue of
noise alone). It keeps the beam's white-noise gain and sidelobes in check under the finitely many snapshots,
and bounds the null depth: an interferer of power P per element is suppressed against the conventional beam
by about ((L + sigma^2) / (M P))^2 in power (L the loading, sigma^2 the noise power), so an interferer
well above the loading is nulled deeply and one below it is left as the conventional beam leaves it.

Weights (w^H x is the beam's output; a(d) the plane-wave steering without the element pattern, w_c the
conventional beam's weights, Hann-tapered and of unit norm, as :func:`radar.imaging.beam_profiles` forms
them):

- "mvdr": w = R^-1 a0 conj(g0) / (a0^H R^-1 a0), the minimum output power under the one constraint
  w^H a0 = g0 = w_c^H a0: the response toward the look direction is the conventional beam's exactly, so a
  return from there keeps its power, the thresholds above the noise floor and the directivity ratio rho keep
  their meaning, and the nadir gain is unity against the conventional beam.
- "lcmv": w = R^-1 C (C^H R^-1 C)^+ f with C = [a0, D1 a0, D2 a0], D_i = diag(-j k p_m . e_i) the derivative
  of a(d) along the two directions e_1, e_2 across the look direction, and f = C^H w_c: the response and its
  slope at the look direction are the conventional beam's (unity toward nadir, and a main lobe as flat at
  its top: a return a degree or two off the steered nadir, the attitude error, is not cancelled). It spends
  two of the M - 1 degrees of freedom on the slope: a 3 x 3 array keeps six for nulls. A derivative that
  vanishes for the array (a ULA across its axis) is a zero column, which the pseudo-inverse drops.

The interference itself (:meth:`AdaptiveBeamformer.project`): the training covariance's eigenvectors above
the loaded noise level that the conventional nadir beam receives through its sidelobes (under a quarter of
their power, ``SIDELOBE_FRACTION``) span the interference. The directivity ratio of an adaptive beam (its
power over the total power of the bin) takes that total without the interference, and a candidate return's
direction (one-source MUSIC on its peak bin, :func:`radar.imaging.array_altitude`) is found on snapshots
projected off it; both leave out only the eigenvectors stronger than a tenth of the data's own power per
element, so the ground's tail, when some of it is in the training bins, is not taken for interference at the
leading edge, where the return is far stronger (a 20 m hover's training covariance holds eight eigenvalues
11-35 dB above the noise: projecting off the seven of them the sidelobe test takes placed the ground's return
25 deg off nadir).

Units: the covariance in the cube's units (W per bin, as the spectra are); directions in the body frame
(docs/conventions.md, "Directions and arrays").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from radar.array import ArrayGeometry
from radar.constants import SPEED_OF_LIGHT_M_S
from radar.errors import ConfigError
from radar.imaging.beams import _taper, beam_profiles
from radar.imaging.cube import RangeCube

#: The beamformers :func:`radar.imaging.beam_profiles` accepts besides the conventional one.
ADAPTIVE_METHODS = ("mvdr", "lcmv")


@dataclass(frozen=True, eq=False)
class AdaptiveBeamformer:
    """MVDR or LCMV weights from a frame's loaded interference-plus-noise covariance (see the module).

    Attributes
    ----------
    method : "mvdr" or "lcmv"
    covariance : (M, M) complex, the loaded training covariance
    inverse : (M, M) complex, its inverse
    noise_power : float, the noise power per element (the training covariance's smallest eigenvalue)
    loading : float, the diagonal loading added, in the covariance's units
    training_bins : (F,) bool, the range bins the covariance was estimated from
    interference_basis : (M, J) complex, orthonormal: the training covariance's eigenvectors above the loaded
        noise level (noise + loading) that the conventional beam along the look direction receives through
        its sidelobes (|w_c^H u|^2 below ``SIDELOBE_FRACTION``): the interferers, not the ground's near nadir
    interference_power : (J,) float, their eigenvalues (power per element, the covariance's units)
    """

    method: str
    covariance: np.ndarray
    inverse: np.ndarray
    noise_power: float
    loading: float
    training_bins: np.ndarray
    interference_basis: np.ndarray
    interference_power: np.ndarray

    def project(self, snapshots) -> np.ndarray:
        """(M, ...) snapshots with the interference that competes with them removed: P x, P = I - U U^H over the
        first axis, U the interference basis's vectors whose eigenvalue exceeds a tenth of the snapshots' mean
        power per element. What a one-source DOA estimate (of a return's peak bin) and the directivity ratio's
        total power see: a weaker interferer leaves them to the bins' own returns, and the ground's tail, when
        some of it is in the training bins through the sidelobes, is weaker than the data at the leading edge
        and is left alone."""
        x = np.asarray(snapshots)
        level = 0.1 * float(np.mean(np.abs(x) ** 2))
        u = self.interference_basis[:, self.interference_power > level]
        if not u.shape[1]:
            return x
        return x - np.tensordot(u, np.tensordot(u.conj().T, x, axes=1), axes=1)

    def weights(self, array: ArrayGeometry, directions, carrier_hz: float, taper: str | None = "hann") -> np.ndarray:
        """(G, M) complex weights steered to ``directions`` (G, 3), body frame; the beam's output is w^H x."""
        d = np.atleast_2d(np.asarray(directions, dtype=float))
        d = d / np.linalg.norm(d, axis=-1, keepdims=True)
        m = array.n_elements
        if self.inverse.shape != (m, m):
            raise ConfigError(f"beamformer: a covariance of {self.inverse.shape[0]} elements, the array has {m}")
        a0 = array.steering(d, carrier_hz=carrier_hz, include_pattern=False)  # (G, M)
        wc = a0 * _taper(array, taper)
        wc = wc / np.linalg.norm(wc, axis=-1, keepdims=True)
        if self.method == "mvdr":
            c = a0[:, :, None]  # (G, M, 1)
        else:
            e1, e2 = _across(d)
            k = 2 * np.pi * carrier_hz / SPEED_OF_LIGHT_M_S
            p = np.asarray(array.relative_positions_m, dtype=float)  # (M, 3)
            c = np.stack([a0, -1j * k * (e1 @ p.T) * a0, -1j * k * (e2 @ p.T) * a0], axis=-1)  # (G, M, K)
        f = np.einsum("gmk,gm->gk", c.conj(), wc)  # (G, K): the conventional beam's response (and slopes)
        ric = np.einsum("mn,gnk->gmk", self.inverse, c)  # R^-1 C
        gram = np.einsum("gmk,gml->gkl", c.conj(), ric)  # C^H R^-1 C, Hermitian
        coef = np.einsum("gkl,gl->gk", np.linalg.pinv(gram, rcond=1e-10, hermitian=True), f)
        return np.einsum("gmk,gk->gm", ric, coef)


def _across(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (G, 3) each across the look directions d (G, 3), orthogonal to d and to each other."""
    ref = np.where(np.abs(d[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = np.cross(d, ref)
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    return e1, np.cross(d, e1)


#: An eigenvector of the training covariance is an interferer's when the conventional beam along the look
#: direction receives less than this fraction of it (|w_c^H u|^2, |u| = 1): it arrives through the sidelobes.
SIDELOBE_FRACTION = 0.25

#: The fraction of the range bins, those of lowest directivity ratio in the conventional beam along the look
#: direction, the covariance is trained on (:func:`training_bins`).
TRAINING_QUANTILE = 0.5


def training_bins(cube: RangeCube, array: ArrayGeometry, look_body, taper: str | None = "hann",
                  quantile: float = TRAINING_QUANTILE) -> np.ndarray:
    """(F,) bool: the range bins the covariance is trained on, those where the conventional beam steered at
    ``look_body`` (3,) has its lowest directivity ratio rho (the ``quantile`` of its profile; the module's
    reasons)."""
    rho = beam_profiles(cube, array, np.asarray(look_body, dtype=float)[None], taper)[1][0]
    return rho <= np.quantile(rho, quantile)


def interference_covariance(cube: RangeCube, array: ArrayGeometry, look_body, method: str = "mvdr",
                            loading_db: float = 10.0, taper: str | None = "hann", bins=None) -> AdaptiveBeamformer:
    """The frame's interference-plus-noise covariance and the beamformer it makes.

    Parameters
    ----------
    cube : RangeCube of the array's elements (M, R, F)
    array : ArrayGeometry of those elements
    look_body : (3,) float, body frame: the direction of the wanted return (nadir), which picks the training bins
    method : "mvdr" or "lcmv"
    loading_db : float, dB
        Diagonal loading above the noise power per element (the training covariance's smallest eigenvalue).
    bins : (F,) bool, optional
        The training bins; default :func:`training_bins` (with ``taper``).

    Returns
    -------
    AdaptiveBeamformer
    """
    if method not in ADAPTIVE_METHODS:
        raise ConfigError(f"method: must be one of {ADAPTIVE_METHODS}, got {method!r}")
    sel = training_bins(cube, array, look_body, taper) if bins is None else np.asarray(bins, dtype=bool)
    if sel.shape != cube.range_m.shape or not sel.any():
        raise ConfigError(f"bins: {int(sel.sum())} training bins of {cube.range_m.size}")
    x = cube.spectra[:, :, sel].reshape(cube.n_elements, -1)  # (M, K) snapshots
    r = (x @ x.conj().T) / x.shape[1]
    r = 0.5 * (r + r.conj().T)
    vals, vecs = np.linalg.eigh(r)
    noise = max(float(vals[0]), np.finfo(float).tiny * 1e6, 1e-12 * float(np.real(np.trace(r))))
    loading = noise * 10 ** (loading_db / 10)
    loaded = r + loading * np.eye(r.shape[0])
    look = np.asarray(look_body, dtype=float)
    wc = array.steering(look / np.linalg.norm(look), carrier_hz=cube.carrier_hz, include_pattern=False)
    wc = wc * _taper(array, taper)
    wc = wc / np.linalg.norm(wc)
    through_sidelobes = np.abs(wc.conj() @ vecs) ** 2 < SIDELOBE_FRACTION
    keep = (vals > noise + loading) & through_sidelobes
    return AdaptiveBeamformer(method, loaded, np.linalg.inv(loaded), noise, loading, sel, vecs[:, keep], vals[keep])


__all__ = ["ADAPTIVE_METHODS", "SIDELOBE_FRACTION", "TRAINING_QUANTILE", "AdaptiveBeamformer",
           "interference_covariance", "training_bins"]
