"""Direction of arrival (DOA) estimation for receive arrays (landing paper, Sec. IV-B).

One module per estimator family over a shared base (:mod:`radar.doa._base`: validation, grids, peak
search and refinement):

- :mod:`radar.doa.covariance`: sample covariance (eq. 18), forward-backward averaging, spatial smoothing;
- :mod:`radar.doa.beamforming`: Bartlett and MVDR (Capon) spectra and estimators;
- :mod:`radar.doa.subspace`: MUSIC (eq. 21) in 1-D (ULA, grid + Newton, or root-MUSIC) and 2-D, and the
  grid-only MUSIC that stops at the grid (for comparison);
- :mod:`radar.doa.rotational`: ESPRIT (TLS, eqs. 22-24) for a ULA and 2-D ESPRIT for a URA;
- :mod:`radar.doa.order`: model order by AIC and MDL (Wax and Kailath 1985);
- :mod:`radar.doa.bounds`: deterministic and stochastic Cramer-Rao bounds (Stoica and Nehorai 1989, 1990),
  on theta for a ULA and on (azimuth, elevation) for any array;

Snapshots are ``(..., M, N)`` complex (elements x snapshots, any leading batch axes, e.g. Monte Carlo
trials); angles are radians. For a :class:`radar.array.ULA`, 1-D angles are theta from broadside (eq. 16).
"""

from radar.doa.beamforming import bartlett, bartlett_spectrum, mvdr, mvdr_spectrum
from radar.doa.bounds import crb_deterministic, crb_deterministic_azel, crb_stochastic, crb_stochastic_azel
from radar.doa.covariance import (
    forward_backward,
    sample_covariance,
    smoothing_indices_ula,
    smoothing_indices_ura,
    spatial_smoothing,
)
from radar.doa.order import aic, information_criteria, mdl
from radar.doa.rotational import esprit, esprit_2d
from radar.doa.subspace import grid_music, music, music_2d, music_spectrum, root_music

__all__ = [
    "aic", "bartlett", "bartlett_spectrum", "crb_deterministic", "crb_deterministic_azel",
    "crb_stochastic", "crb_stochastic_azel",
    "esprit", "esprit_2d", "forward_backward", "grid_music", "information_criteria", "mdl", "music",
    "music_2d", "music_spectrum", "mvdr", "mvdr_spectrum", "root_music", "sample_covariance",
    "smoothing_indices_ula", "smoothing_indices_ura", "spatial_smoothing",
]
