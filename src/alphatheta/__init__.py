"""alphatheta: alpha/theta EEG analysis before vs after a treatment.

Importing the package does no work: it binds names only (no file reads, no matplotlib,
no MNE, no edfio). The pipeline is read (:mod:`alphatheta.io`) -> PSD
(:mod:`alphatheta.spectrum`) -> bands (:mod:`alphatheta.bands`) -> analysis and
comparison (:mod:`alphatheta.analysis`) -> tables and report; :mod:`alphatheta.pipeline`
wires them and :mod:`alphatheta.cli` is a thin command line over it.
"""

from alphatheta.analysis import (
    Analysis,
    AnalysisSettings,
    Comparison,
    GroupStatistics,
    analyze,
    compare,
    paired_statistics,
    rank_biserial,
)
from alphatheta.bands import (
    DEFAULT_BANDS,
    DEFAULT_TOTAL_RANGE_HZ,
    Band,
    BandPowers,
    Ratios,
    alpha_theta_ratio,
    band_mask,
    band_powers,
    integrate_band,
    median_frequency,
    peak_frequency,
)
from alphatheta.errors import AlphaThetaError, InputError
from alphatheta.io import (
    SubjectPair,
    read_csv,
    read_edf,
    read_npy,
    read_npz,
    read_pairs,
    read_recording,
)
from alphatheta.recording import Recording, select_channels
from alphatheta.spectrum import Spectrum, WelchSettings, average_channels, welch_psd

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_BANDS",
    "DEFAULT_TOTAL_RANGE_HZ",
    "AlphaThetaError",
    "Analysis",
    "AnalysisSettings",
    "Band",
    "BandPowers",
    "Comparison",
    "GroupStatistics",
    "InputError",
    "Ratios",
    "Recording",
    "Spectrum",
    "SubjectPair",
    "WelchSettings",
    "__version__",
    "alpha_theta_ratio",
    "analyze",
    "average_channels",
    "band_mask",
    "band_powers",
    "compare",
    "integrate_band",
    "median_frequency",
    "paired_statistics",
    "peak_frequency",
    "rank_biserial",
    "read_csv",
    "read_edf",
    "read_npy",
    "read_npz",
    "read_pairs",
    "read_recording",
    "select_channels",
    "welch_psd",
]
