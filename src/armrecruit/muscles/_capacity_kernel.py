"""Force capacity of rigid-tendon Thelen muscles in two compiled passes (numba, ``cache=True``).

:func:`armrecruit.muscles.force.columns_capacity` evaluates, for each frame and muscle, the
equations of :mod:`armrecruit.muscles.force` (the module docstring there): fiber length with
OpenSim's floor, pennation, fiber velocity, and the active and passive tendon forces at full
activation from the Thelen (2003) curves of :mod:`armrecruit.muscles.curves`
(``active_force_length``, ``force_velocity``, ``passive_force_length``), as

1. :func:`fiber_pass`: fiber length and velocity, the sine of the pennation and the
   arguments of the curves' exponentials;
2. numpy's ``arcsin``, ``exp`` and ``expm1`` on those arrays, in place (numpy's SIMD
   versions are several times faster than the C library's scalar ones a compiled loop calls);
3. :func:`force_pass`: the force-velocity curve and the tendon forces.

Three compiled or SIMD passes over the (n, m) elements replace ~30 numpy passes and their
temporaries. The kernels release the GIL, so ``columns_capacity`` runs blocks of frames on
threads (frames are independent: the blocks give bitwise the answer of one pass).

Numerics: plain IEEE arithmetic, no ``fastmath``, the operations of the numpy formulas in
their order (fiber length and pennation are bitwise numpy's: the C library's ``hypot`` is
numpy's), except :math:`\\cos\\alpha`, taken as :math:`(L_{mt} - l_{ts}) / l_m` off the
floor (the same quantity, without the ``cos(arcsin(.))`` round trip, which loses up to
~tan^2(alpha) ulps). The results agree with the numpy formulas to 1e-12 relative; near
:math:`\\tilde v = -1` (:math:`f_V \\to 0`) the active force agrees to 1e-12 :math:`F_0`,
as :math:`f_V` amplifies the last-bit difference of the velocity there. The tests check
this against the numpy formulas, and that the activations and forces of the static
optimization downstream agree to 1e-9. NaN inputs give NaN, as in numpy.

This module imports numba, so :mod:`armrecruit.muscles.force` imports it on first use only.
"""

from __future__ import annotations

import math

from armrecruit._numba_cache import njit  # cache=True falls back to no cache (C6)

__all__ = ["fiber_pass", "force_pass"]


@njit(cache=True, nogil=True)
def fiber_pass(length_m, speed_m_s, constants, fiber_length_out, ratio_out, velocity_out,
               active_argument_out, passive_argument_out):  # fmt: skip
    """First pass: fiber length and velocity, and the arguments of the transcendental calls.

    Parameters
    ----------
    length_m, speed_m_s : numpy.ndarray, shape (n, m)
        Muscle-tendon lengths (m) and lengthening speeds (m/s).
    constants : numpy.ndarray, shape (16, 1, m) or (16, n, m)
        Per-muscle rows (or per frame and muscle): slack length, pennation height, minimum
        fiber length, optimal fiber length, :math:`v_{max} l_{opt}`, :math:`F_0`,
        ``kshape_active``, ``kshape_passive``, ``fmax_muscle_strain``, ``af``, ``flen``,
        the three force-velocity extrapolation constants
        (:func:`armrecruit.muscles.curves.extrapolation_constants`), then
        :math:`e^{k^{PE}} - 1` and :math:`2 + 2/A_f`.
    fiber_length_out, ratio_out, velocity_out : numpy.ndarray, shape (n, m)
        Fiber length (m), :math:`\\min(h / l_m, 1)` (the sine of the pennation), fiber
        velocity (m/s).
    active_argument_out, passive_argument_out : numpy.ndarray, shape (n, m)
        :math:`-(\tilde l - 1)^2/\\gamma` (for ``exp``) and
        :math:`k^{PE} \\max(\tilde l - 1, 0)/\varepsilon_0^M` (for ``expm1``).
    """
    n, m = length_m.shape
    per_frame = constants.shape[1] > 1
    for i in range(n):  # frames outer: the (n, m) arrays are read and written in order
        k = i if per_frame else 0
        for j in range(m):
            along = length_m[i, j] - constants[0, k, j]
            if along < 0.0:
                along = 0.0
            height = constants[1, k, j]
            floor = constants[2, k, j]
            unclamped = math.hypot(along, height)
            at_floor = unclamped <= floor
            fiber = floor if unclamped < floor else unclamped
            ratio = height / fiber
            ratio_out[i, j] = 1.0 if ratio > 1.0 else ratio
            # cos(alpha) = (L_mt - l_ts) / l_m off the floor; at the floor v_m = 0
            velocity_out[i, j] = 0.0 if at_floor else speed_m_s[i, j] * (along / fiber)
            fiber_length_out[i, j] = fiber
            normalized = fiber / constants[3, k, j]
            active_argument_out[i, j] = -((normalized - 1.0) ** 2) / constants[6, k, j]
            stretch = normalized - 1.0
            if stretch < 0.0:
                stretch = 0.0
            passive_argument_out[i, j] = constants[7, k, j] * stretch / constants[8, k, j]


@njit(cache=True, nogil=True)
def force_pass(length_m, constants, passive, fiber_length, pennation, velocity, active_inout,
               passive_inout):  # fmt: skip
    r"""Second pass: the tendon forces, from the first pass and ``exp``/``expm1`` of it.

    Parameters
    ----------
    length_m, constants : numpy.ndarray
        As in :func:`fiber_pass`.
    passive : bool
        Compute the passive force (else zeros).
    fiber_length, pennation, velocity : numpy.ndarray, shape (n, m)
        Fiber length (m), pennation (rad), fiber velocity (m/s).
    active_inout, passive_inout : numpy.ndarray, shape (n, m)
        In: :math:`f_L` and :math:`e^{k^{PE}(\ldots)} - 1`; out: active and passive tendon
        force at full activation (N).
    """
    n, m = length_m.shape
    per_frame = constants.shape[1] > 1
    for i in range(n):
        k = i if per_frame else 0
        for j in range(m):
            fiber = fiber_length[i, j]
            if fiber == constants[2, k, j]:  # at the floor (NaN is not)
                cos_pennation = math.cos(pennation[i, j])
                active_inout[i, j] = 0.0
            else:
                along = length_m[i, j] - constants[0, k, j]
                if along < 0.0:
                    along = 0.0
                cos_pennation = along / fiber
                v = velocity[i, j] / constants[4, k, j]
                af = constants[9, k, j]
                flen = constants[10, k, j]
                # f_V as armrecruit.muscles._kernels.force_velocity_ufunc (the same formula,
                # inline: numba's cache does not notice a change to another module's function)
                if v <= 0.0:
                    shortening = -1.0 if v < -1.0 else v
                    f_v = af * (1.0 + shortening) / (af - shortening)
                elif v <= constants[12, k, j]:
                    c = constants[15, k, j] * v
                    f_v = (flen - 1.0 + c * flen) / (flen - 1.0 + c)
                else:
                    f_v = constants[11, k, j] + (v - constants[12, k, j]) / constants[13, k, j]
                active_inout[i, j] = constants[5, k, j] * active_inout[i, j] * f_v * cos_pennation
            if passive:
                f_p = passive_inout[i, j] / constants[14, k, j]
                passive_inout[i, j] = constants[5, k, j] * f_p * cos_pennation
            else:
                passive_inout[i, j] = 0.0
