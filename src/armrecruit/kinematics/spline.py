"""Interpolating quintic splines with natural end conditions (OpenSim's ``GCVSpline``).

OpenSim's InverseDynamicsTool and static optimization differentiate coordinates through
``GCVSplineSet(5, storage, 0.0)``: a degree-5 spline through every sample (error variance 0,
so no smoothing). Its end conditions are the natural ones of Woltring's GCVSPL, the 3rd and
4th derivatives vanish at both ends; ``scipy.interpolate.make_interp_spline`` with
``k=5`` and those four extra conditions builds the same spline (agreement with OpenSim 4.6
on the tutorial motion: ~4e-13 rad/s and ~1e-10 rad/s^2, ``tests/kinematics``). scipy's
default ("not-a-knot") end conditions differ by up to ~1.2 rad/s^2 near the ends.

Speed: the collocation matrix depends on the sample times only, so :class:`_NaturalQuintic`
factors it once and every spline on that grid (the angles, then the speeds, in
``compute_kinematics``) costs one banded triangular solve. This repeats, step by step, the
arithmetic of ``make_interp_spline`` (its ``gbsv`` is ``gbtrf`` followed by ``gbtrs``), so the
coefficients are bit-for-bit the same. The matrix is assembled with two private scipy helpers
because ``make_interp_spline`` cannot return its factorization: at 121 frames one spline
costs 59 us instead of 103 us, and the two splines of ``accelerations_from="speeds"`` 71 us
instead of 206 us (at 10^5 frames 40 ms against 43 ms, and 50 ms against 86 ms:
``benchmarks/bench_kinematics.py``). Where scipy lacks them (scipy < 1.15),
``make_interp_spline`` itself is called. The factorizations of recent grids are kept
(:data:`SPLINE_FACTORS`, bounded in count and bytes).
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict

import numpy as np
import scipy
from scipy.interpolate import BSpline, make_interp_spline
from scipy.linalg import get_lapack_funcs

from armrecruit.errors import InputError

try:  # the matrix assembly of make_interp_spline (private scipy helpers, scipy >= 1.15)
    from scipy.interpolate import _dierckx
    from scipy.interpolate._bsplines import _handle_lhs_derivatives

    _HAVE_COLOC = hasattr(_dierckx, "_coloc")
    # the C evaluation behind BSpline.__call__ (its Python part is array-API dispatch, checks
    # and reshapes: ~3 us an evaluation, bench_kinematics.py); the six-argument form that
    # returns its array is scipy >= 1.16's (1.15's takes an output array as a seventh)
    _HAVE_EVALUATE = hasattr(_dierckx, "evaluate_spline") and tuple(
        int(part) for part in scipy.__version__.split(".")[:2]
    ) >= (1, 16)
except ImportError:  # pragma: no cover - other scipy versions take the public path
    _HAVE_COLOC = _HAVE_EVALUATE = False

__all__ = [
    "MIN_SPLINE_FRAMES",
    "NATURAL_QUINTIC_BC",
    "SPLINE_FACTORS",
    "SplineFactors",
    "natural_quintic_spline",
    "spline_derivatives",
]

SPLINE_DEGREE = 5
MIN_SPLINE_FRAMES = SPLINE_DEGREE + 1
# (derivative order, value) at the left end, then the right end.
NATURAL_QUINTIC_BC = ([(3, 0.0), (4, 0.0)], [(3, 0.0), (4, 0.0)])
_BC_ORDERS = np.array([3, 4])


class _NaturalQuintic:
    """The factored collocation system of the natural quintic spline on one time grid.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Sample times that passed the checks of :func:`natural_quintic_spline`.
    """

    def __init__(self, time_s: np.ndarray) -> None:
        k = SPLINE_DEGREE
        self.time_s = time_s
        self.knots = np.r_[(time_s[0],) * k, time_s, (time_s[-1],) * k]
        self.knots.setflags(write=False)
        self.n_coefficients = self.knots.size - k - 1
        self.lu: np.ndarray | None = None
        self.pivots: np.ndarray | None = None
        if not _HAVE_COLOC:  # pragma: no cover
            return
        # make_interp_spline's left-hand side: collocation rows + the end-derivative rows
        n_left = n_right = len(NATURAL_QUINTIC_BC[0])
        ab = np.zeros((3 * k + 1, self.n_coefficients), dtype=np.float64, order="F")
        _dierckx._coloc(time_s, self.knots, k, ab.T, n_left)
        _handle_lhs_derivatives(self.knots, k, time_s[0], ab, k, k, _BC_ORDERS)
        _handle_lhs_derivatives(
            self.knots, k, time_s[-1], ab, k, k, _BC_ORDERS, offset=self.n_coefficients - n_right
        )
        gbtrf, self._gbtrs = get_lapack_funcs(("gbtrf", "gbtrs"), (ab,))
        lu, pivots, info = gbtrf(ab, k, k, overwrite_ab=True)
        if info != 0 or not np.isfinite(lu).all():
            raise _singular(time_s)
        self.lu, self.pivots = lu, pivots

    @property
    def nbytes(self) -> int:
        """Bytes of the arrays this factorization holds (times, knots, LU band, pivots)."""
        arrays = (self.time_s, self.knots, self.lu, self.pivots)
        return sum(array.nbytes for array in arrays if array is not None)

    def coefficients(self, values: np.ndarray) -> np.ndarray:
        """B-spline coefficients (n + 4,) or (n + 4, k) of the spline through ``values``.

        Bit-for-bit those of ``make_interp_spline(time_s, values, k=5,
        bc_type=NATURAL_QUINTIC_BC, axis=0)`` (knots :attr:`knots`), C-contiguous.
        """
        if self.lu is None:  # pragma: no cover - scipy < 1.15
            try:
                spline = make_interp_spline(
                    self.time_s, values, k=SPLINE_DEGREE, bc_type=NATURAL_QUINTIC_BC, axis=0
                )
            except np.linalg.LinAlgError:
                raise _singular(self.time_s) from None
            return np.ascontiguousarray(spline.c)
        n_left = len(NATURAL_QUINTIC_BC[0])
        rhs = np.zeros((self.n_coefficients, math.prod(values.shape[1:])))
        rhs[n_left : n_left + values.shape[0]] = values.reshape(values.shape[0], -1)
        coefficients, info = self._gbtrs(
            self.lu, SPLINE_DEGREE, SPLINE_DEGREE, rhs, self.pivots, overwrite_b=True
        )
        if info != 0:  # pragma: no cover
            raise ValueError(f"illegal value in {-info}-th argument of internal gbtrs")
        return np.ascontiguousarray(coefficients.reshape((self.n_coefficients, *values.shape[1:])))


class SplineFactors:
    """The factored spline systems of the most recent time grids (thread-safe, bounded).

    Factoring the collocation system costs more than solving it for a short motion, and a
    run differentiates the same grid several times (angles, then speeds; each variant of
    ``reproduce``; each call of a notebook loop or a load sweep). Grids of up to
    ``max_frames`` frames are kept, the ``size`` most recent whose factorizations together
    hold at most ``max_bytes`` (a grid of 10^5 frames holds ~15 MB: its LU band, knots and
    times; the default 64 MiB keeps four); a factorization is immutable, so sharing it is
    safe. This is the kinematics' one cache (``benchmarks/bench_kinematics.py`` measures it).

    Parameters
    ----------
    size : int, optional
        Most grids kept.
    max_frames : int, optional
        Longest grid kept; longer ones are factored without hashing their times (a grid
        of 4 x 10^5 frames holds ~62 MB, so the default is about what ``max_bytes`` keeps).
    max_bytes : int, optional
        Most bytes all kept factorizations hold together.
    """

    def __init__(self, size: int = 8, max_frames: int = 400_000, max_bytes: int = 64 << 20) -> None:
        self.size, self.max_frames, self.max_bytes = size, max_frames, max_bytes
        self._entries: OrderedDict[bytes, _NaturalQuintic] = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    def get(self, time_s: np.ndarray) -> _NaturalQuintic:
        """The factorization of ``time_s`` (a checked, strictly increasing grid)."""
        if time_s.size > self.max_frames:
            return _NaturalQuintic(time_s)
        key = np.ascontiguousarray(time_s, dtype=np.float64).tobytes()
        with self._lock:
            found = self._entries.get(key)
            if found is not None:
                self._entries.move_to_end(key)
                return found
        factor = _NaturalQuintic(np.frombuffer(key, dtype=np.float64))  # read-only, no copy
        size_bytes = factor.nbytes  # its times are the key's bytes
        if size_bytes > self.max_bytes:
            return factor
        with self._lock:
            if key not in self._entries:
                self._entries[key] = factor
                self._bytes += size_bytes
            while len(self._entries) > self.size or self._bytes > self.max_bytes:
                self._bytes -= self._entries.popitem(last=False)[1].nbytes
        return factor

    def clear(self) -> None:
        """Forget every factorization."""
        with self._lock:
            self._entries.clear()
            self._bytes = 0


def _singular(time_s: np.ndarray) -> InputError:
    """The error for a grid whose collocation matrix is numerically singular."""
    steps_s = np.diff(time_s)
    return InputError(
        "expected sample times whose steps are resolvable at their magnitude (a regular "
        f"spline system); found times from {float(time_s[0]):.6g} s to "
        f"{float(time_s[-1]):.6g} s with steps from {float(steps_s.min()):.3g} s to "
        f"{float(steps_s.max()):.3g} s; fix: correct the time column"
    )


def _checked_factor(time_s: np.ndarray, values: np.ndarray) -> _NaturalQuintic:
    """The input checks of :func:`natural_quintic_spline`, then the grid's factorization."""
    if time_s.ndim != 1 or values.ndim not in (1, 2) or values.shape[0] != time_s.size:
        raise InputError(
            f"expected time_s (n,) and values (n,) or (n, k) with time on axis 0; found "
            f"{time_s.shape} and {values.shape}; fix: pass matching arrays"
        )
    if time_s.size < MIN_SPLINE_FRAMES:
        raise InputError(
            f"expected at least {MIN_SPLINE_FRAMES} frames for a quintic spline; found "
            f"{time_s.size}; fix: give a longer trajectory or pass "
            "derivatives='finite-difference' (--derivatives finite-difference)"
        )
    if not np.isfinite(time_s).all():
        raise _not_finite()
    _check_finite_values(values)
    if (time_s[1:] <= time_s[:-1]).any():  # np.diff(time_s) <= 0 for finite times
        raise InputError(
            "expected strictly increasing time for the spline; found equal or decreasing "
            "steps; fix: sort the frames and drop duplicates"
        )
    return SPLINE_FACTORS.get(time_s)


def _not_finite() -> InputError:
    """The error for NaN or inf in a spline's times or values."""
    return InputError(
        "expected finite time and values for the spline; found NaN or inf; fix: fill "
        "missing samples"
    )


def _check_finite_values(values: np.ndarray) -> None:
    """Refuse NaN or inf in the values of a spline (the message of :func:`_checked_factor`);
    a second spline on a grid already factored needs only this check."""
    if not np.isfinite(values).all():
        raise _not_finite()


#: The process's spline factorizations (:class:`SplineFactors`).
SPLINE_FACTORS = SplineFactors()


def _derivative(
    knots: np.ndarray, coefficients: np.ndarray, degree: int
) -> tuple[np.ndarray, np.ndarray, int]:
    """Knots, coefficients and degree of the first derivative of a spline.

    The formula of ``BSpline.derivative`` (``splder``),
    :math:`c'_i = k (c_{i+1} - c_i) / (t_{i+k+1} - t_{i+1})`, with the same operations
    (so the same values), without its padding, copies and array-API dispatch.

    Parameters
    ----------
    knots : ndarray, shape (n + degree + 1,)
    coefficients : ndarray, shape (n,) or (n, k)
        At least the first n rows are used (time on axis 0).
    degree : int
        >= 1; no interior knot repeated ``degree`` times or more.

    Returns
    -------
    tuple
        ``(knots[1:-1], c', degree - 1)``, ``c'`` of shape (n - 1,) or (n - 1, k),
        C-contiguous.
    """
    n = knots.size - degree - 1
    dt = knots[degree + 1 : degree + n] - knots[1:n]
    dt = dt.reshape((-1,) + (1,) * (coefficients.ndim - 1))
    derivative = (coefficients[1:n] - coefficients[: n - 1]) * degree / dt
    return knots[1:-1], np.ascontiguousarray(derivative), degree - 1


def _evaluate(
    knots: np.ndarray, coefficients: np.ndarray, degree: int, at_s: np.ndarray
) -> np.ndarray:
    """``BSpline(knots, coefficients, degree)(at_s)`` (time on axis 0).

    The one C call that ``BSpline.__call__`` makes (``extrapolate=True``, ``nu=0``) on the
    arrays it would pass, so the values are the same bits.
    """
    if not _HAVE_EVALUATE:  # pragma: no cover - other scipy versions take the public path
        return BSpline.construct_fast(knots, coefficients, degree, axis=0)(at_s)
    at_s = np.asarray(at_s)
    coefficients = np.ascontiguousarray(coefficients)
    values = _dierckx.evaluate_spline(
        np.ascontiguousarray(knots),
        coefficients.reshape(coefficients.shape[0], -1),
        degree,
        np.ascontiguousarray(at_s.ravel(), dtype=np.float64),
        0,
        True,
    )
    return values.reshape(at_s.shape + coefficients.shape[1:])


def natural_quintic_spline(time_s: np.ndarray, values: np.ndarray) -> BSpline:
    """Quintic spline through every sample, 3rd and 4th derivatives zero at both ends.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing sample times (s), ``n >= 6``; need not be uniform.
    values : ndarray, shape (n,) or (n, k)
        Samples (any unit), time on axis 0.

    Returns
    -------
    scipy.interpolate.BSpline
        The spline (vector valued along axis 1 for 2-D ``values``); ``.derivative(j)``
        gives the j-th derivative in unit / s^j.

    Raises
    ------
    InputError
        Fewer than 6 samples, shapes disagree, non-finite input or time not increasing.

    References
    ----------
    Woltring, H. J. (1986). A Fortran package for generalized, cross-validatory spline
    smoothing and differentiation. Adv. Eng. Software 8(2):104-113 (OpenSim's GCVSpline).
    """
    time_s = np.asarray(time_s, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    factor = _checked_factor(time_s, values)
    return BSpline.construct_fast(factor.knots, factor.coefficients(values), SPLINE_DEGREE, axis=0)


def spline_derivatives(
    time_s: np.ndarray, values: np.ndarray, at_s: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Value, 1st and 2nd derivative of the natural quintic spline through the samples.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing sample times (s), ``n >= 6``.
    values : ndarray, shape (n,) or (n, k)
        Samples (unit u), time on axis 0.
    at_s : ndarray, shape (p,), optional
        Where to evaluate (s), inside ``[time_s[0], time_s[-1]]``; default ``time_s``.

    Returns
    -------
    value : ndarray, shape (p,) or (p, k)
        The spline (u); equals ``values`` at the samples.
    first : ndarray, shape (p,) or (p, k)
        First derivative (u/s).
    second : ndarray, shape (p,) or (p, k)
        Second derivative (u/s^2).

    Raises
    ------
    InputError
        As :func:`natural_quintic_spline`, or ``at_s`` outside the sampled range.
    """
    spline = natural_quintic_spline(time_s, values)
    at_s = np.asarray(time_s if at_s is None else at_s, dtype=np.float64)
    t0, t1 = float(np.asarray(time_s)[0]), float(np.asarray(time_s)[-1])
    if at_s.size and (at_s.min() < t0 or at_s.max() > t1):
        raise InputError(
            f"expected evaluation times within the samples [{t0:g}, {t1:g}] s; found "
            f"[{at_s.min():g}, {at_s.max():g}] s; fix: do not extrapolate the spline"
        )
    return spline(at_s), spline.derivative(1)(at_s), spline.derivative(2)(at_s)
