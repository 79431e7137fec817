"""OpenSim's low-pass filter of coordinates, reproduced with scipy.

OpenSim's InverseDynamicsTool and AnalyzeTool (static optimization) filter coordinates as
``Storage.pad(N // 2)`` followed by ``Storage.lowpassIIR(cutoff)``:

1. pad ``N // 2`` samples at each end by odd reflection about the end value
   (``2 x[0] - x[i]``), which keeps value and slope continuous at the ends;
2. a 3rd-order Butterworth low-pass designed by the bilinear transform with pre-warping
   (``scipy.signal.butter(3, cutoff / (fs / 2))``);
3. run forward, then backward over the padded record (``scipy.signal.sosfiltfilt`` with
   ``padlen=0``, the padding being OpenSim's): zero phase, effective order 6, and the
   -3 dB point of one pass becomes the -6 dB point of the pair. **The cutoff is not
   corrected for the double pass** (as in OpenSim), so the gain at ``cutoff_hz`` is 1/2,
   not 1/sqrt(2).

Start-up: each pass starts in the steady state of its first sample (scipy's ``sosfilt_zi``
scaled by it). OpenSim's recursion copies the first three samples of each pass unfiltered,
which is the steady state of a constant signal, so the two nearly agree: on OpenSim's
tutorial motion at 6 Hz within 7.2e-6 rad (last frames) and ~1e-6 rad in the middle
(``tests/kinematics``). Starting from rest instead (``lfilter`` with a zero state) leaves a
start-up transient proportional to the padded end values: 1.6e-4 rad at the last frame.
"""

from __future__ import annotations

from threading import Lock

import numpy as np
from scipy import signal

# scipy's C kernel behind signal.sosfilt: the same arithmetic without the ~20 us of argument
# checks per call, which are most of the filter's cost on short motions (the two passes take
# 11 us instead of 55 us at 121 frames, the same 4.3 ms at 10^5 frames:
# benchmarks/bench_kinematics.py). A scipy without it takes the public signal.sosfilt.
try:
    from scipy.signal._sosfilt import _sosfilt
except ImportError:  # pragma: no cover - a scipy without the private kernel
    _sosfilt = None

from armrecruit.errors import InputError

__all__ = [
    "BUTTERWORTH_DESIGNS",
    "BUTTERWORTH_ORDER",
    "MIN_FILTER_FRAMES",
    "MIN_NORMALIZED_CUTOFF",
    "UNIFORM_TOLERANCE",
    "filter_padded_opensim",
    "lowpass_opensim",
    "pad_odd_reflection",
    "uniform_sample_rate_hz",
]

BUTTERWORTH_ORDER = 3
# At least two samples per state of the 3rd-order recursion, so each pass sees more data than
# start-up; and odd reflection of N // 2 samples needs N >= 2 anyway.
MIN_FILTER_FRAMES = 2 * BUTTERWORTH_ORDER
# Uniform sampling: each step may differ from the median step by this fraction of the largest
# |time| (or of the duration, if larger). Files print time with a fixed number of digits
# (OpenSim: 8 decimals, so steps of 1/120 s read 0.00833333 or 0.00833334, a 1.2e-6 relative
# step difference); a relative-to-step tolerance would refuse OpenSim's own files.
UNIFORM_TOLERANCE = 1e-6
# Lowest cutoff as a fraction of the Nyquist frequency: below it the double-precision
# Butterworth design loses its unit DC gain (error 2e-10 at 1e-4, 4e-6 at 1e-6, 1e-2 at 1e-8)
# and its steady state becomes singular (1e-10).
MIN_NORMALIZED_CUTOFF = 1e-4


def uniform_sample_rate_hz(time_s: np.ndarray) -> float:
    """Sampling rate of uniformly sampled time stamps.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing time (s), n >= 2.

    Returns
    -------
    float
        ``(n - 1) / (t[-1] - t[0])`` (Hz).

    Raises
    ------
    InputError
        Fewer than two frames, or a step differs from the median step by more than
        ``UNIFORM_TOLERANCE`` x max(|t|, duration); the message names the first such step.
    """
    time_s = np.asarray(time_s, dtype=np.float64)
    if time_s.ndim != 1 or time_s.size < 2:
        raise InputError(
            f"expected at least 2 time stamps to find a sampling rate; found shape "
            f"{time_s.shape}; fix: give a longer trajectory"
        )
    duration_s = float(time_s[-1] - time_s[0])
    steps_s = time_s[1:] - time_s[:-1]  # np.diff without its wrapper: the same values
    # the median step, so that one gap is reported as that gap, not as every other step
    median_dt_s = _median(steps_s)
    tolerance_s = UNIFORM_TOLERANCE * max(float(np.abs(time_s).max()), duration_s)
    outside = np.abs(steps_s - median_dt_s) > tolerance_s
    if outside.any():
        bad = np.flatnonzero(outside)
        i = int(bad[0])
        raise InputError(
            f"expected uniform sampling for the low-pass filter (steps {median_dt_s:.6g} s "
            f"within {tolerance_s:.2g} s); found a step of {time_s[i + 1] - time_s[i]:.6g} s "
            f"from t = {time_s[i]:.6g} s to {time_s[i + 1]:.6g} s ({bad.size} such step(s)); "
            "fix: resample the trajectory uniformly or pass lowpass_hz=None (no --lowpass-hz)"
        )
    return (time_s.size - 1) / duration_s


def _median(values: np.ndarray) -> float:
    """``float(np.median(values))`` of a non-empty 1-D array, by one sort.

    The same value as numpy's: the middle element, or the mean of the two middle ones
    (their sum halved, as ``np.mean`` computes it); NaN if any value is NaN.
    """
    ordered = np.sort(values)
    if np.isnan(ordered[-1]):  # np.sort puts NaN last; np.median returns NaN then
        return float("nan")
    half = ordered.size // 2
    if ordered.size % 2:
        return float(ordered[half])
    return float((ordered[half - 1] + ordered[half]) / 2.0)


def pad_odd_reflection(values: np.ndarray, n_pad: int) -> np.ndarray:
    """Pad ``n_pad`` samples at each end by odd reflection about the end values.

    ``pre[i] = 2 x[0] - x[n_pad - i]`` and ``post[i] = 2 x[-1] - x[-2 - i]``: OpenSim's
    ``Storage.pad``. Applied to time stamps it extends a uniform grid.

    Parameters
    ----------
    values : ndarray, shape (n,) or (n, k)
        Samples, time on axis 0, ``n > n_pad``.
    n_pad : int
        Samples added at each end, ``0 <= n_pad < n``.

    Returns
    -------
    ndarray, shape (n + 2 n_pad,) or (n + 2 n_pad, k)
        The padded samples; the original ones sit at ``[n_pad : n_pad + n]``.

    Raises
    ------
    InputError
        ``n_pad`` is negative or not smaller than the number of samples.
    """
    values = np.asarray(values, dtype=np.float64)
    n = values.shape[0]
    if not 0 <= n_pad < n:
        raise InputError(
            f"expected 0 <= n_pad < {n} (the number of samples); found n_pad = {n_pad}; "
            "fix: pad at most n - 1 samples"
        )
    pre = 2.0 * values[0] - values[n_pad:0:-1]
    post = 2.0 * values[-1] - values[-2 : -2 - n_pad : -1]
    return np.concatenate([pre, values, post], axis=0)


def _check_filter_input(values: np.ndarray, sample_rate_hz: float, cutoff_hz: float) -> None:
    if not np.isfinite(sample_rate_hz) or sample_rate_hz <= 0.0:
        raise InputError(
            f"expected a positive finite sample rate; found {float(sample_rate_hz):.6g} Hz; "
            "fix: check the time column"
        )
    nyquist_hz = 0.5 * sample_rate_hz
    lowest_hz = MIN_NORMALIZED_CUTOFF * nyquist_hz
    if not (np.isfinite(cutoff_hz) and lowest_hz <= cutoff_hz < nyquist_hz):
        raise InputError(
            f"expected a low-pass cutoff in [{lowest_hz:.3g}, {nyquist_hz:.6g}) Hz, from "
            f"{MIN_NORMALIZED_CUTOFF:g} x up to the Nyquist frequency {nyquist_hz:.6g} Hz (half "
            f"of {sample_rate_hz:.6g} Hz); found {float(cutoff_hz):.6g} Hz; fix: pass a "
            "cutoff in that range, such as 6 Hz"
        )
    if values.ndim not in (1, 2) or values.shape[0] < MIN_FILTER_FRAMES:
        raise InputError(
            f"expected at least {MIN_FILTER_FRAMES} frames (time on axis 0) to low-pass "
            f"filter; found shape {values.shape}; fix: give a longer trajectory or pass "
            "lowpass_hz=None (no --lowpass-hz)"
        )
    if not np.all(np.isfinite(values)):
        raise InputError(
            "expected finite values to filter; found NaN or inf; fix: fill missing samples"
        )


class _ButterworthDesigns:
    """SOS coefficients and unit-step initial state of OpenSim's Butterworth, per cutoff.

    The one cache of the kinematics, and why it is kept: ``scipy.signal.butter(...,
    output="sos")`` with ``sosfilt_zi`` costs ~0.45 ms, five times the whole kinematics of a
    121-frame motion (~0.08 ms), and depends on the ratio ``cutoff / Nyquist`` only, which a
    sweep or a notebook repeats (benchmarks/bench_kinematics.py). At most ``size`` designs
    are kept (~100 bytes each); arrays are read-only.
    """

    def __init__(self, size: int = 64) -> None:
        self.size = size
        self._designs: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self._lock = Lock()

    def get(self, normalized_cutoff: float) -> tuple[np.ndarray, np.ndarray]:
        """``(sos, zi)``: ``butter(BUTTERWORTH_ORDER, normalized_cutoff, output="sos")``
        and ``sosfilt_zi(sos)`` (the steady state for a unit input); cutoff in (0, 1)."""
        with self._lock:
            design = self._designs.get(normalized_cutoff)
        if design is not None:
            return design
        sos = signal.butter(BUTTERWORTH_ORDER, normalized_cutoff, output="sos")
        zi = signal.sosfilt_zi(sos)
        sos.setflags(write=False)
        zi.setflags(write=False)
        with self._lock:
            if len(self._designs) >= self.size:
                self._designs.pop(next(iter(self._designs)))
            self._designs[normalized_cutoff] = (sos, zi)
        return sos, zi

    def clear(self) -> None:
        """Forget every design."""
        with self._lock:
            self._designs.clear()


BUTTERWORTH_DESIGNS = _ButterworthDesigns()


def _sosfilt_steady(sos: np.ndarray, zi: np.ndarray, columns: np.ndarray) -> None:
    """Filter each row of ``columns`` (k, n) in place, starting in the steady state of its
    first sample (``sosfilt(sos, x, zi=zi * x[0])``)."""
    state = zi[np.newaxis] * columns[:, :1, np.newaxis]  # (k, n_sections, 2), C-contiguous
    sos = sos.copy()  # the kernel wants writable buffers; the cached one is read-only
    if _sosfilt is not None:
        _sosfilt(sos, columns, state)
    else:  # pragma: no cover - public API, same arithmetic
        columns[:] = signal.sosfilt(sos, columns, axis=-1, zi=np.moveaxis(state, 0, 1))[0]


def _sosfiltfilt_steady(sos: np.ndarray, zi: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``scipy.signal.sosfiltfilt(sos, values, axis=0, padlen=0)`` for 1-D or 2-D ``values``.

    The same two passes (forward from the steady state of the first sample, then backward
    from the steady state of the last output) with the coefficients and initial state
    precomputed.
    """
    columns = np.array(values.reshape(values.shape[0], -1).T, order="C")  # (k, n) copy
    _sosfilt_steady(sos, zi, columns)
    columns = np.ascontiguousarray(columns[:, ::-1])
    _sosfilt_steady(sos, zi, columns)
    return columns[:, ::-1].T.reshape(values.shape)


def filter_padded_opensim(
    values: np.ndarray, *, sample_rate_hz: float, cutoff_hz: float
) -> np.ndarray:
    """Pad as OpenSim does and filter forward and backward; keep the padded frames.

    The padded, filtered record is what OpenSim fits its splines to, so derivatives at the
    first and last original frames see filtered neighbours instead of an end condition.

    Parameters
    ----------
    values : ndarray, shape (n,) or (n, k)
        Uniformly sampled values, time on axis 0, ``n >= MIN_FILTER_FRAMES``.
    sample_rate_hz : float
        Sampling rate (Hz).
    cutoff_hz : float
        Cutoff of the single-pass Butterworth design (Hz), ``0 < cutoff_hz < fs / 2``.

    Returns
    -------
    ndarray, shape (n + 2 (n // 2), ...)
        The filtered padded record; the original frames sit at ``[n // 2 : n // 2 + n]``.

    Raises
    ------
    InputError
        Cutoff outside (0, Nyquist), fewer than ``MIN_FILTER_FRAMES`` frames, non-finite
        values.
    """
    values = np.asarray(values, dtype=np.float64)
    _check_filter_input(values, sample_rate_hz, cutoff_hz)
    padded = pad_odd_reflection(values, values.shape[0] // 2)
    sos, zi = BUTTERWORTH_DESIGNS.get(cutoff_hz / (0.5 * sample_rate_hz))
    # sosfiltfilt(sos, padded, axis=0, padlen=0): the padding is OpenSim's, done above; each
    # pass starts in the steady state of its first sample (like OpenSim, which copies its
    # first three samples unfiltered)
    return _sosfiltfilt_steady(sos, zi, padded)


def lowpass_opensim(values: np.ndarray, *, sample_rate_hz: float, cutoff_hz: float) -> np.ndarray:
    """Low-pass filter as OpenSim's tools do; return only the original frames.

    Odd-reflection padding of ``n // 2`` samples at each end, 3rd-order Butterworth
    (bilinear, pre-warped) run forward and backward, each pass started in the steady state
    of its first sample: zero phase, effective order 6, cutoff not corrected for the double
    pass (the gain at ``cutoff_hz`` is 1/2).

    Parameters
    ----------
    values : ndarray, shape (n,) or (n, k)
        Uniformly sampled values (any unit), time on axis 0, ``n >= MIN_FILTER_FRAMES`` (6).
    sample_rate_hz : float
        Sampling rate (Hz); see :func:`uniform_sample_rate_hz`.
    cutoff_hz : float
        Cutoff of the single-pass design (Hz), ``0 < cutoff_hz < sample_rate_hz / 2``.

    Returns
    -------
    ndarray, same shape as ``values``
        Filtered values (same unit).

    Raises
    ------
    InputError
        Cutoff outside (0, Nyquist), fewer than 6 frames, non-finite values.

    References
    ----------
    OpenSim 4 source, ``Storage::pad``, ``Storage::lowpassIIR`` and ``Signal::LowpassIIR``
    (https://github.com/opensim-org/opensim-core, OpenSim/Common/Storage.cpp, Signal.cpp).
    Winter, D. A. (2009). Biomechanics and Motor Control of Human Movement, 4th ed., ch. 3
    (double-pass Butterworth and its cutoff).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(121) / 120.0
    >>> smooth = lowpass_opensim(np.sin(2 * np.pi * t), sample_rate_hz=120.0, cutoff_hz=6.0)
    >>> bool(np.max(np.abs(smooth - np.sin(2 * np.pi * t))) < 1e-2)
    True
    """
    values = np.asarray(values, dtype=np.float64)
    _check_filter_input(values, sample_rate_hz, cutoff_hz)
    n = values.shape[0]
    n_pad = n // 2
    filtered = filter_padded_opensim(values, sample_rate_hz=sample_rate_hz, cutoff_hz=cutoff_hz)
    return filtered[n_pad : n_pad + n].copy()
