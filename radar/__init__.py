"""FM-CW radar altimeter models: waveform, antennas and arrays, link budget, propagation, beat-signal
synthesis, detection, direction of arrival and imaging.

This package depends on numpy, scipy and finufft only; geometry arrives through the ray protocol in
:mod:`radar.geometry`.
"""

from radar.errors import ConfigError
from radar.waveform import FMCWParams

__all__ = ["ConfigError", "FMCWParams"]
