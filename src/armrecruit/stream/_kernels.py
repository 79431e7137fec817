"""Compiled per-frame path of the estimator (numba, ``cache=True``).

One call of :func:`step_frame` takes one frame of joint angles
through every stage the offline pipeline runs over all frames at once, with the same
equations, on state and buffers allocated once by :class:`armrecruit.stream.Estimator`:

1. the causal filter and differentiator (:mod:`armrecruit.kinematics.causal`, its compiled
   step shared with the offline function);
2. inverse dynamics, the two-link chain of :mod:`armrecruit.dynamics.inverse` (its
   trigonometric-polynomial coefficients), and the assist torque when configured;
3. muscle geometry: Pigeon's polynomials (:mod:`armrecruit.muscles.pigeon`, with its arm26
   variants) or the arm26 surrogate's separable piecewise cubics
   (:mod:`armrecruit.muscles.arm26_surrogate`), evaluated as ``scipy.interpolate.PPoly``
   does;
4. Thelen force capacity at full activation (:mod:`armrecruit.muscles.force`);
5. static optimization of the one frame by the solver's own compiled kernel
   (:func:`armrecruit.optimization._kernels.solve_frames`, reached through
   :mod:`armrecruit.stream._solver`, this package's one link to the solver), whose rare
   doubtful frames are settled in Python (``estimator.py``).

Plain IEEE arithmetic (no ``fastmath``): the values agree with the offline stages to
rounding (the transcendental functions come from the C library instead of numpy).

Packed arrays (indices below): ``fp`` holds the scalar parameters, ``mus`` the (16, m)
muscle constants, ``geo`` the Pigeon tables, ``scratch`` the solver's one-frame buffers and
``out`` the result of the frame.
"""

from __future__ import annotations

import math
from pathlib import Path

import armrecruit.kinematics._causal_kernels as _causal_module
import armrecruit.optimization._kernels as _solver_module
from armrecruit._numba_cache import njit  # cache=True falls back to no cache (C6)
from armrecruit.kinematics._causal_kernels import causal_step
from armrecruit.optimization.status import SolveStatus
from armrecruit.stream._solver import solve_frames


def _drop_stale_cache() -> None:
    """Delete this module's numba cache when a compiled function it calls has changed.

    numba invalidates a cache when its own source file changes, not when a function it
    calls from another module does (``causal_step``, the solver's ``solve_frames``): the
    cached kernels would run the old code. Files in the default cache folder
    (``__pycache__`` beside this file) older than either dependency are removed, so the
    kernels compile again.
    """
    cache = Path(__file__).with_name("__pycache__")
    if not cache.is_dir():
        return
    newest = max(Path(m.__file__).stat().st_mtime for m in (_causal_module, _solver_module))
    for path in cache.glob(f"{Path(__file__).stem}.*.nb[ic]"):
        try:
            if path.stat().st_mtime < newest:
                path.unlink()
        except OSError:  # another process removed it first, or a read-only install
            pass


_drop_stale_cache()

__all__ = ["finish_frame", "step_frame"]

# fp: chain coefficients (21), gravity-only chain coefficients (21), then scalars
FP_CHAIN = 0
FP_GRAVITY = 21
FP_EXPONENT = 42
FP_LO = 43
FP_HI = 44
FP_GAIN = 45  # reserve torque T (N m), 0 without reserves
FP_RTOL = 46
FP_MAX_ITER = 47
FP_FEAS_TOL = 48
FP_RATE = 49
FP_PASSIVE = 50
FP_IDEAL = 51
FP_ASSIST_MODE = 52  # 0 none, 1 fraction of the joint moment, 2 gravity compensation
FP_ASSIST_FACTOR = 53
FP_ASSIST_MASK = 54  # two entries: 1 at an assisted coordinate
FP_Q_MIN = 56  # two entries: arm26 surrogate fitted range
FP_Q_MAX = 58
FP_GEO_KIND = 60  # 0 Pigeon, 1 the arm26 surrogate
FP_SHOULDER_ARM26 = 61  # Pigeon variant: arm26's shoulder moment arms
FP_LENGTH_ARM26 = 62  # Pigeon variant: arm26's lengths and speeds
FP_M26 = 63  # muscles of the arm26 surrogate
FP_ELBOW_ARM26 = 64  # Pigeon variant: arm26's elbow moment arms (BRD keeps Pigeon's)
FP_SIZE = 65

# mus rows
MU_F0, MU_LOPT, MU_LTS, MU_HEIGHT, MU_LMIN, MU_VMAX = 0, 1, 2, 3, 4, 5
MU_KA, MU_KP, MU_STRAIN, MU_AF, MU_FLEN = 6, 7, 8, 9, 10
MU_FV_T, MU_V_T, MU_SLOPE_T, MU_EXPM1_KP = 11, 12, 13, 14
MU_ROWS = 16

# out layout
OUT_TIME, OUT_Q, OUT_QD, OUT_QDD, OUT_MOMENT, OUT_ASSIST, OUT_RESERVE = 0, 1, 3, 5, 7, 9, 11
OUT_FEASIBLE, OUT_RESIDUAL, OUT_ACTIVATION = 13, 14, 15

CODE_OK = 0
CODE_NOT_FINITE = 1
CODE_DOUBTFUL = 3
STATUS_FALLBACK = int(SolveStatus.FALLBACK)  # >= this needs the Python settle


def scratch_size(m: int) -> int:
    """Length of the ``scratch`` buffer for m muscles (see :func:`scratch_views`)."""
    return 7 * m + 11


@njit(cache=True, nogil=True)
def scratch_views(scratch, m):
    """The solver's one-frame arrays and the frame's muscle arrays, as views of ``scratch``."""
    a_matrix = scratch[0 : 2 * m].reshape(1, 2, m)
    b = scratch[2 * m : 2 * m + 2].reshape(1, 2)
    u = scratch[2 * m + 2 : 2 * m + 4].reshape(1, 2)
    nu = scratch[2 * m + 4 : 2 * m + 6].reshape(1, 2)
    target = scratch[2 * m + 6 : 2 * m + 8].reshape(1, 2)
    dist = scratch[2 * m + 8 : 2 * m + 9]
    a = scratch[2 * m + 9 : 3 * m + 9].reshape(1, m)
    r = scratch[3 * m + 9 : 5 * m + 9].reshape(2, m)
    fa = scratch[5 * m + 9 : 6 * m + 9]
    fpas = scratch[6 * m + 9 : 7 * m + 9]
    moment = scratch[7 * m + 9 : 7 * m + 11]  # what the muscles must produce
    return a_matrix, b, u, nu, target, dist, a, r, fa, fpas, moment


@njit(cache=True, nogil=True)
def _filter(method, restart, q_in, fcoef, fstate, fp, out):
    """The causal filter of kinematics/causal.py on both coordinates; q, qd, qdd to out."""
    for j in range(2):
        q, qd, qdd = causal_step(method, restart, q_in[j], j, fcoef, fstate, fp[FP_RATE])
        out[OUT_Q + j] = q
        out[OUT_QD + j] = qd
        out[OUT_QDD + j] = qdd


@njit(cache=True, nogil=True)
def _tau(fp, base, q1, q2, qd1, qd2, qdd1, qdd2):
    """tau = M qdd + C + G of dynamics/_kernels.py with the coefficients at fp[base:]."""
    m11_0, m11_1, m11_2 = fp[base], fp[base + 1], fp[base + 2]
    m11_3, m11_4 = fp[base + 3], fp[base + 4]
    m12_0, m12_1, m12_2, m22 = fp[base + 5], fp[base + 6], fp[base + 7], fp[base + 8]
    g = base + 9  # g1s (3), g1c (3), g2 (6)
    t = math.tan(0.5 * q1)
    t2 = t * t
    inv = 1.0 / (1.0 + t2)
    c1 = (1.0 - t2) * inv
    s1 = (2.0 * t) * inv
    t = math.tan(0.5 * q2)
    t2 = t * t
    inv = 1.0 / (1.0 + t2)
    c = (1.0 - t2) * inv
    s = (2.0 * t) * inv
    cos2 = c * c - s * s
    sin2 = 2.0 * c * s
    big_m11 = m11_0 + m11_1 * c + m11_2 * s + m11_3 * cos2 + m11_4 * sin2
    dm11 = m11_2 * c - m11_1 * s + (2.0 * m11_4) * cos2 - (2.0 * m11_3) * sin2
    big_m12 = m12_0 + m12_1 * c + m12_2 * s
    dm12 = m12_2 * c - m12_1 * s
    gv1 = s1 * (fp[g] + fp[g + 1] * c + fp[g + 2] * s) - c1 * (
        fp[g + 3] + fp[g + 4] * c + fp[g + 5] * s
    )
    gv2 = (
        fp[g + 6] * s
        + fp[g + 7] * c
        + c1 * (fp[g + 8] * s + fp[g + 9] * c)
        + s1 * (fp[g + 10] * s + fp[g + 11] * c)
    )
    tau1 = big_m11 * qdd1 + big_m12 * qdd2 + (dm11 * qd1 + dm12 * qd2) * qd2 + gv1
    tau2 = big_m12 * qdd1 + m22 * qdd2 - 0.5 * dm11 * qd1 * qd1 + gv2
    return tau1, tau2


@njit(cache=True, nogil=True)
def _dynamics(fp, out, moment):
    """Joint moments, assist torque and the moment left to the muscles (written to out)."""
    q1, q2 = out[OUT_Q], out[OUT_Q + 1]
    tau1, tau2 = _tau(
        fp, FP_CHAIN, q1, q2, out[OUT_QD], out[OUT_QD + 1], out[OUT_QDD], out[OUT_QDD + 1]
    )
    out[OUT_MOMENT] = tau1
    out[OUT_MOMENT + 1] = tau2
    mode = fp[FP_ASSIST_MODE]
    if mode == 1.0:
        base1, base2 = tau1, tau2
    elif mode == 2.0:
        base1, base2 = _tau(fp, FP_GRAVITY, q1, q2, 0.0, 0.0, 0.0, 0.0)
    else:
        base1, base2 = 0.0, 0.0
    factor = fp[FP_ASSIST_FACTOR]
    assist1 = factor * fp[FP_ASSIST_MASK] * base1
    assist2 = factor * fp[FP_ASSIST_MASK + 1] * base2
    out[OUT_ASSIST] = assist1
    out[OUT_ASSIST + 1] = assist2
    moment[0] = tau1 - assist1
    moment[1] = tau2 - assist2


@njit(cache=True, nogil=True)
def _force_velocity(v, af, flen, fv_threshold, v_threshold, slope_threshold):
    """muscles/_kernels.force_velocity_scalar for one value."""
    if v <= 0.0:
        shortening = -1.0 if v < -1.0 else v
        return af * (1.0 + shortening) / (af - shortening)
    if v <= v_threshold:
        c = (2.0 + 2.0 / af) * v
        return (flen - 1.0 + c * flen) / (flen - 1.0 + c)
    return fv_threshold + (v - v_threshold) / slope_threshold


@njit(cache=True, nogil=True)
def _capacity(fp, mus, length, speed, i, fa, fpas):
    """Force capacity of muscle i (muscles/force.py ``_columns_capacity``)."""
    f0 = mus[MU_F0, i]
    height = mus[MU_HEIGHT, i]
    min_length = mus[MU_LMIN, i]
    along = max(length - mus[MU_LTS, i], 0.0)
    unclamped = math.hypot(along, height)
    at_floor = unclamped <= min_length
    fiber = max(unclamped, min_length)
    cos_pennation = math.cos(math.asin(min(height / fiber, 1.0)))
    velocity = 0.0 if at_floor else speed * cos_pennation
    if fp[FP_IDEAL] != 0.0:
        fa[i] = f0
        fpas[i] = 0.0
        return
    normalized = fiber / mus[MU_LOPT, i]
    f_l = math.exp(-((normalized - 1.0) ** 2) / mus[MU_KA, i])
    f_v = _force_velocity(
        velocity / mus[MU_VMAX, i],
        mus[MU_AF, i],
        mus[MU_FLEN, i],
        mus[MU_FV_T, i],
        mus[MU_V_T, i],
        mus[MU_SLOPE_T, i],
    )
    fa[i] = 0.0 if at_floor else f0 * f_l * f_v * cos_pennation
    if fp[FP_PASSIVE] != 0.0:
        stretch = max(normalized - 1.0, 0.0)
        f_p = math.expm1(mus[MU_KP, i] * stretch / mus[MU_STRAIN, i]) / mus[MU_EXPM1_KP, i]
        fpas[i] = f0 * f_p * cos_pennation
    else:
        fpas[i] = 0.0


@njit(cache=True, nogil=True)
def _solve(fp, scratch, status, iters, m):
    """Static optimization of the frame (optimization/static.py), by the solver's kernel."""
    a_matrix, b, u, nu, target, dist, a, r, fa, fpas, moment = scratch_views(scratch, m)
    for j in range(2):
        passive = 0.0
        for i in range(m):
            a_matrix[0, j, i] = r[j, i] * fa[i]
            passive += r[j, i] * fpas[i]
        b[0, j] = moment[j] - passive
    solve_frames(
        a_matrix, b, fp[FP_EXPONENT], fp[FP_LO], fp[FP_HI], fp[FP_GAIN], fp[FP_GAIN], fp[FP_RTOL],
        int(fp[FP_MAX_ITER]), a, u, nu, target, dist, status, iters,
    )  # fmt: skip
    return status[0] >= STATUS_FALLBACK


@njit(cache=True, nogil=True)
def finish_frame(fp, scratch, m, out):
    """Forces, reserves, residual and feasibility from the solved activations (to out)."""
    _, _, u, _, _, dist, a, r, fa, fpas, moment = scratch_views(scratch, m)
    gain = fp[FP_GAIN]
    worst = 0.0
    for i in range(m):
        out[OUT_ACTIVATION + i] = a[0, i]
        out[OUT_ACTIVATION + m + i] = a[0, i] * fa[i] + fpas[i]
    for j in range(2):
        reserve = u[0, j] * gain if gain > 0.0 else 0.0
        achieved = 0.0
        for i in range(m):
            achieved += r[j, i] * out[OUT_ACTIVATION + m + i]
        out[OUT_RESERVE + j] = reserve
        worst = max(worst, abs(achieved + reserve - moment[j]))
    out[OUT_RESIDUAL] = worst
    out[OUT_FEASIBLE] = 1.0 if (gain > 0.0 or dist[0] <= fp[FP_FEAS_TOL]) else 0.0


@njit(cache=True, nogil=True)
def _muscles_and_solve(fp, mus, scratch, status, iters, m, lengths, speeds, out):
    _, _, _, _, _, _, _, _, fa, fpas, _ = scratch_views(scratch, m)
    for i in range(m):
        _capacity(fp, mus, lengths[i], speeds[i], i, fa, fpas)
    if _solve(fp, scratch, status, iters, m):
        return CODE_DOUBTFUL
    finish_frame(fp, scratch, m, out)
    return CODE_OK


@njit(cache=True, nogil=True)
def _finite(q_in):
    return q_in.shape[0] == 2 and math.isfinite(q_in[0]) and math.isfinite(q_in[1])


@njit(cache=True, nogil=True)
def _ppoly(coefficients, breakpoints, x, values):
    """Every column of a PPoly at x (scipy's find_interval and evaluate_poly1)."""
    n = breakpoints.shape[0]
    low = 0
    high = n - 2
    if x >= breakpoints[n - 1]:
        low = n - 2
    else:  # the largest interval whose left end is <= x
        while low < high:
            mid = (low + high + 1) // 2
            if breakpoints[mid] <= x:
                low = mid
            else:
                high = mid - 1
    s = x - breakpoints[low]
    k = coefficients.shape[0]
    for col in range(coefficients.shape[2]):
        result = 0.0
        z = 1.0
        for kp in range(k):
            result += coefficients[k - kp - 1, low, col] * z
            z *= s
        values[col] = result


@njit(cache=True, nogil=True)
def _arm26(fp, u_c, u_x, v_c, v_x, col_key, out, work):
    """The arm26 surrogate at the frame's pose: work[2] = lengths, arms about q1, q2 (3 m26)
    and work[3, :m26] = lengthening speeds (muscles/arm26_surrogate.py ``evaluate``)."""
    m26 = int(fp[FP_M26])
    q1 = min(max(out[OUT_Q], fp[FP_Q_MIN]), fp[FP_Q_MAX])  # clipped to the fitted range
    q2 = min(max(out[OUT_Q + 1], fp[FP_Q_MIN + 1]), fp[FP_Q_MAX + 1])
    u = work[0]
    v = work[1]
    total = work[2]
    _ppoly(u_c, u_x, q1, u)
    _ppoly(v_c, v_x, q2, v)
    for key in range(3 * m26):
        total[key] = 0.0
    for col in range(col_key.shape[0]):
        total[col_key[col]] += u[col] * v[col]
    for i in range(m26):
        work[3, i] = -(total[m26 + i] * out[OUT_QD] + total[2 * m26 + i] * out[OUT_QD + 1])


@njit(cache=True, nogil=True)
def _pigeon(fp, geo, out, r, lengths, speeds):
    """Pigeon (1996) moment arms and integrated lengths (muscles/pigeon.py ``evaluate``).

    ``geo`` rows: 0-5 the scaled polynomial coefficients, 6-11 their antiderivative's,
    12 the shoulder moment arm, 13 the reference length, 14 the antiderivative at the
    reference elbow angle, 15 the reference shoulder angle.
    """
    theta = out[OUT_Q + 1] * (180.0 / math.pi)  # np.degrees
    shoulder = out[OUT_Q]
    zero_shoulder = fp[FP_SHOULDER_ARM26] != 0.0  # arm26's arms replace Pigeon's constants
    for i in range(geo.shape[1]):
        arm = 0.0
        antiderivative = 0.0
        power = 1.0
        for d in range(6):
            arm += power * geo[d, i]
            power *= theta
            antiderivative += power * geo[6 + d, i]
        arm = 1e-3 * arm
        change = math.radians(1.0) * 1e-3 * (antiderivative - geo[14, i])
        lengths[i] = geo[13, i] - geo[12, i] * (shoulder - geo[15, i]) - change
        r[0, i] = 0.0 if zero_shoulder else geo[12, i]
        r[1, i] = arm
        speeds[i] = -(r[0, i] * out[OUT_QD] + arm * out[OUT_QD + 1])


@njit(cache=True, nogil=True)
def step_frame(method, restart, q_in, fcoef, fstate, fp, mus, geo, u_c, u_x, v_c, v_x, col_key, ours, theirs, work, scratch, status, iters, out):  # noqa: E501  # fmt: skip
    """One frame through every stage; returns a CODE_* value.

    ``fp[FP_GEO_KIND]``: 0 Pigeon (``geo``; with ``fp[FP_LENGTH_ARM26]`` the muscles
    ``ours`` take arm26's lengths and speeds, with ``fp[FP_SHOULDER_ARM26]`` and
    ``fp[FP_ELBOW_ARM26]`` its shoulder and elbow moment arms, from arm26's columns
    ``theirs``), 1 the arm26 surrogate alone.
    ``work`` (6, W): the surrogate's u, v and outputs, arm26 speeds, lengths, speeds.
    """
    if not _finite(q_in):
        return CODE_NOT_FINITE
    m = mus.shape[1]
    _filter(method, restart, q_in, fcoef, fstate, fp, out)
    _, _, _, _, _, _, _, r, _, _, moment = scratch_views(scratch, m)
    _dynamics(fp, out, moment)
    lengths = work[4]
    speeds = work[5]
    if fp[FP_GEO_KIND] == 1.0:
        _arm26(fp, u_c, u_x, v_c, v_x, col_key, out, work)
        for i in range(m):
            lengths[i] = work[2, i]
            r[0, i] = work[2, m + i]
            r[1, i] = work[2, 2 * m + i]
            speeds[i] = work[3, i]
    else:
        _pigeon(fp, geo, out, r, lengths, speeds)
        if fp[FP_LENGTH_ARM26] != 0.0:
            _arm26(fp, u_c, u_x, v_c, v_x, col_key, out, work)
            m26 = int(fp[FP_M26])
            for k in range(ours.shape[0]):
                i = ours[k]
                t = theirs[k]
                if fp[FP_SHOULDER_ARM26] != 0.0:
                    r[0, i] = work[2, m26 + t]
                if fp[FP_ELBOW_ARM26] != 0.0:
                    r[1, i] = work[2, 2 * m26 + t]
                lengths[i] = work[2, t]
                speeds[i] = work[3, t]
    return _muscles_and_solve(fp, mus, scratch, status, iters, m, lengths, speeds, out)
