"""Force capacity of rigid-tendon Thelen muscles at full activation.

For each frame and muscle, with a rigid tendon of length :math:`l_{ts}` and OpenSim's
constant-thickness pennation model (height :math:`h = l_{opt} \\sin\\alpha_0`):

.. math::
    l_m = \\sqrt{(L_{mt} - l_{ts})^2 + h^2}, \\quad
    \\cos\\alpha = (L_{mt} - l_{ts}) / l_m, \\quad
    v_m = \\dot L_{mt} \\cos\\alpha,

    F^{act} = F_0 f_L(l_m/l_{opt}) f_V(v_m / (v_{max} l_{opt})) \\cos\\alpha, \\qquad
    F^{pas} = F_0 f_P(l_m/l_{opt}) \\cos\\alpha,

the tendon force at activation *a* being :math:`a F^{act} + F^{pas}`. This is what OpenSim
4.6's ``Thelen2003Muscle::calcInextensibleTendonActiveFiberForce(s, 1.0)`` returns for the
active part (OpenSim's static optimization uses it).

Degenerate lengths: as in OpenSim's ``MuscleFixedWidthPennationModel``, the fiber length is
floored at :math:`l_{min} = \\max(0.01\\,l_{opt},\\; h/\\sin\\alpha_{max})` with
:math:`\\alpha_{max} = \\arccos 0.1` (84.3 deg); a non-positive :math:`L_{mt} - l_{ts}` counts as
zero. A fiber at the floor (including every :math:`L_{mt} \\le l_{ts}`) produces no active
force and has zero fiber velocity, as in OpenSim; its pennation is
:math:`\\arcsin(h/l_{min})`.

References
----------
Thelen DG (2003), J Biomech Eng 125:70. OpenSim 4.6 ``Thelen2003Muscle`` and
``MuscleFixedWidthPennationModel`` (opensim-core).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from armrecruit._blocks import run_in_frame_blocks
from armrecruit._frozen import freeze_array_fields
from armrecruit.errors import InputError
from armrecruit.muscles.curves import extrapolation_constants
from armrecruit.muscles.geometry import GeometryState, check_muscle_names
from armrecruit.muscles.parameters import ThelenParameters

__all__ = [
    "MAXIMUM_PENNATION_RAD",
    "ForceCapacity",
    "MuscleColumns",
    "columns_capacity",
    "minimum_fiber_length_m",
    "muscle_capacity",
]

#: OpenSim's ``Thelen2003Muscle`` default ``maximum_pennation_angle``, acos(0.1).
MAXIMUM_PENNATION_RAD = float(np.arccos(0.1))
#: OpenSim's lower bound on fiber length as a fraction of the optimal length.
MINIMUM_FIBER_LENGTH_LOPT = 0.01


@dataclass(frozen=True)
class ForceCapacity:
    """What each muscle can pull at each frame at full activation.

    Parameters
    ----------
    active_force_n : numpy.ndarray, shape (n, m)
        Active force along the tendon at a = 1, :math:`F_0 f_L f_V \\cos\\alpha`, N.
    passive_force_n : numpy.ndarray, shape (n, m)
        Passive force along the tendon, :math:`F_0 f_P \\cos\\alpha`, N (zeros when off).
    fiber_length_m : numpy.ndarray, shape (n, m)
        Fiber length, m.
    fiber_velocity_m_s : numpy.ndarray, shape (n, m)
        Fiber lengthening velocity, m/s.
    pennation_rad : numpy.ndarray, shape (n, m)
        Pennation angle, rad.
    muscle_names : tuple of str
        The m muscles in column order.
    """

    active_force_n: np.ndarray
    passive_force_n: np.ndarray
    fiber_length_m: np.ndarray
    fiber_velocity_m_s: np.ndarray
    pennation_rad: np.ndarray
    muscle_names: tuple[str, ...]

    def __post_init__(self) -> None:
        expected = np.shape(self.active_force_n)
        if len(expected) != 2 or expected[1] != len(self.muscle_names):
            raise InputError(
                f"expected active_force_n of shape (n, {len(self.muscle_names)}), found "
                f"{expected}; fix: one column per muscle"
            )
        for name in ("passive_force_n", "fiber_length_m", "fiber_velocity_m_s", "pennation_rad"):
            if np.shape(getattr(self, name)) != expected:
                raise InputError(
                    f"expected {name} of shape {expected}, found {np.shape(getattr(self, name))}; "
                    "fix: all arrays are (frame, muscle)"
                )
        object.__setattr__(self, "muscle_names", tuple(self.muscle_names))
        freeze_array_fields(self)

    def force_n(self, activation: np.ndarray) -> np.ndarray:
        """Tendon force :math:`a F^{act} + F^{pas}` for activations of shape (n, m), N."""
        return np.asarray(activation, dtype=float) * self.active_force_n + self.passive_force_n


def minimum_fiber_length_m(parameters: ThelenParameters) -> float:
    """OpenSim's lower bound on the fiber length of a fixed-width pennated fiber.

    Parameters
    ----------
    parameters : ThelenParameters

    Returns
    -------
    float
        :math:`\\max(0.01\\,l_{opt},\\; l_{opt}\\sin\\alpha_0 / \\sin\\alpha_{max})`, m.
    """
    height = parameters.optimal_fiber_length_m * np.sin(parameters.pennation_at_optimal_rad)
    return float(
        max(
            MINIMUM_FIBER_LENGTH_LOPT * parameters.optimal_fiber_length_m,
            height / np.sin(MAXIMUM_PENNATION_RAD),
        )
    )


def _column(parameters: Sequence[ThelenParameters], name: str) -> np.ndarray:
    column = np.array([getattr(p, name) for p in parameters], dtype=float)
    column.setflags(write=False)
    return column


def _constant(parameters: Sequence[ThelenParameters], name: str) -> float | np.ndarray:
    """A curve constant: one float when every muscle has the same value, else (m,)."""
    column = _column(parameters, name)
    return float(column[0]) if column.size and np.all(column == column[0]) else column


@dataclass(frozen=True)
class MuscleColumns:
    """The constants of m muscles as read-only (m,) arrays, for one pass over all columns.

    Build it with :meth:`from_parameters`; every attribute but ``names`` is an (m,) array
    in the muscles' order (the :class:`ThelenParameters` field of the same name, or the
    derived quantity named). The curve constants (``kshape_active`` and after) are one
    float when all muscles share the value (the presets do): broadcasting a scalar is
    cheaper and gives each column the same values.
    """

    names: tuple[str, ...]
    max_force_n: np.ndarray
    optimal_length_m: np.ndarray
    slack_length_m: np.ndarray
    height_m: np.ndarray  # l_opt sin(alpha_0)
    min_length_m: np.ndarray  # minimum_fiber_length_m of each muscle
    vmax_m_s: np.ndarray  # v_max l_opt
    kshape_active: float | np.ndarray
    kshape_passive: float | np.ndarray
    fmax_muscle_strain: float | np.ndarray
    af: float | np.ndarray
    flen: float | np.ndarray
    fv_linear_extrap_threshold: float | np.ndarray
    # extrapolation_constants(af, flen, fv_linear_extrap_threshold), computed once per set
    fv_extrapolation: tuple[Any, ...]

    @cached_property
    def _kernel_rows(self) -> np.ndarray | None:
        """The compiled kernels' (16, 1, m) constant rows; None if a constant is per frame."""
        rows = _rows(self)
        if any(np.ndim(row) == 2 for row in rows):  # the uncertainty engine's samples
            return None
        m = len(self.names)
        shared = np.stack([np.broadcast_to(row, (m,)) for row in rows])[:, None, :]
        shared.setflags(write=False)
        return shared

    @classmethod
    def from_parameters(cls, parameters: Sequence[ThelenParameters]) -> MuscleColumns:
        """Stack the constants of ``parameters`` (one :class:`ThelenParameters` per muscle)."""
        optimal_length_m = _column(parameters, "optimal_fiber_length_m")
        height_m = optimal_length_m * np.sin(_column(parameters, "pennation_at_optimal_rad"))
        min_length_m = np.array([minimum_fiber_length_m(p) for p in parameters])
        vmax_m_s = _column(parameters, "max_contraction_velocity_lopt_s") * optimal_length_m
        for derived in (height_m, min_length_m, vmax_m_s):
            derived.setflags(write=False)
        af = _constant(parameters, "af")
        flen = _constant(parameters, "flen")
        threshold = _constant(parameters, "fv_linear_extrap_threshold")
        return cls(
            names=tuple(p.name for p in parameters),
            max_force_n=_column(parameters, "max_isometric_force_n"),
            optimal_length_m=optimal_length_m,
            slack_length_m=_column(parameters, "tendon_slack_length_m"),
            height_m=height_m,
            min_length_m=min_length_m,
            vmax_m_s=vmax_m_s,
            kshape_active=_constant(parameters, "kshape_active"),
            kshape_passive=_constant(parameters, "kshape_passive"),
            fmax_muscle_strain=_constant(parameters, "fmax_muscle_strain"),
            af=af,
            flen=flen,
            fv_linear_extrap_threshold=threshold,
            fv_extrapolation=_plain(extrapolation_constants(af, flen, threshold)),
        )


def muscle_capacity(
    parameters: Sequence[ThelenParameters],
    state: GeometryState,
    *,
    passive: bool = True,
    ideal: bool = False,
) -> ForceCapacity:
    """Active and passive force capacity of rigid-tendon Thelen muscles.

    Parameters
    ----------
    parameters : sequence of ThelenParameters
        One per muscle, in the order (and with the names) of ``state.muscle_names``.
    state : GeometryState
        Muscle-tendon lengths (n, m) and lengthening speeds (n, m).
    passive : bool, keyword-only
        Include the passive fiber force (the study's "with passive force"); zeros if False.
    ideal : bool, keyword-only
        Ideal force generators (OpenSim's ``use_muscle_physiology = false``): active = F0,
        passive = 0; fiber quantities are still computed.

    Returns
    -------
    ForceCapacity

    Raises
    ------
    InputError
        If the muscle names or their number differ from the geometry's.

    Notes
    -----
    See the module docstring for the equations and the degenerate-length rule.
    """
    check_muscle_names(
        state.muscle_names,
        [p.name for p in parameters],
        what="parameters for muscles",
        fix="give the parameters in the geometry's muscle order",
    )
    return columns_capacity(
        MuscleColumns.from_parameters(parameters), state, passive=passive, ideal=ideal
    )


def _plain(constants: tuple[Any, ...]) -> tuple[Any, ...]:
    """Read-only arrays, or floats where the constants are shared (0-d results)."""
    out: list[Any] = []
    for value in constants:
        array = np.asarray(value, dtype=float)
        if array.ndim == 0:
            out.append(float(array))
        else:
            array.setflags(write=False)
            out.append(array)
    return tuple(out)


def _ideal_capacity(columns: MuscleColumns, state: GeometryState) -> ForceCapacity:
    """Ideal force generators: active = F0, passive = 0, the fiber quantities as usual."""
    height_m = columns.height_m
    min_length_m = columns.min_length_m
    along_tendon_m = np.maximum(state.length_m - columns.slack_length_m, 0.0)
    unclamped_m = np.hypot(along_tendon_m, height_m)
    at_floor = unclamped_m <= min_length_m
    fiber_length_m = np.maximum(unclamped_m, min_length_m)
    pennation_rad = np.arcsin(np.minimum(height_m / fiber_length_m, 1.0))
    cos_pennation = np.cos(pennation_rad)
    fiber_velocity_m_s = np.where(at_floor, 0.0, state.lengthening_speed_m_s * cos_pennation)
    return ForceCapacity(
        active_force_n=np.broadcast_to(columns.max_force_n, fiber_length_m.shape).copy(),
        passive_force_n=np.zeros_like(fiber_length_m),
        fiber_length_m=fiber_length_m,
        fiber_velocity_m_s=fiber_velocity_m_s,
        pennation_rad=pennation_rad,
        muscle_names=columns.names,
    )


def _kernel_constants(columns: MuscleColumns, n: int) -> np.ndarray:
    """The (16, 1, m) rows of the capacity kernels, (16, n, m) if a constant is per frame.

    The order of :func:`armrecruit.muscles._capacity_kernel.fiber_pass`; the last two rows,
    :math:`e^{k^{PE}} - 1` and :math:`2 + 2/A_f`, are computed here as numpy computed them.
    The (16, 1, m) rows are computed once per :class:`MuscleColumns`.
    """
    shared = columns._kernel_rows
    if shared is not None:
        return shared
    return np.stack([np.broadcast_to(row, (n, len(columns.names))) for row in _rows(columns)])


def _rows(columns: MuscleColumns) -> tuple[Any, ...]:
    return (
        columns.slack_length_m, columns.height_m, columns.min_length_m,
        columns.optimal_length_m, columns.vmax_m_s, columns.max_force_n,
        columns.kshape_active, columns.kshape_passive, columns.fmax_muscle_strain,
        columns.af, columns.flen, *columns.fv_extrapolation,
        np.expm1(columns.kshape_passive), 2.0 + 2.0 / np.asarray(columns.af),
    )  # fmt: skip


def _capacity_in_blocks(
    columns: MuscleColumns,
    state: GeometryState,
    passive: bool,
    outputs: tuple[np.ndarray, ...],
) -> None:
    """Run the compiled capacity kernel over all frames, in frame blocks on threads.

    The kernel releases the GIL and frames are independent, so blocks side by side give
    bitwise the answer of one pass (:func:`armrecruit._blocks.run_in_frame_blocks`).
    """
    from armrecruit.muscles._capacity_kernel import fiber_pass, force_pass  # numba: first use

    length_m = np.ascontiguousarray(state.length_m, dtype=float)
    speed_m_s = np.ascontiguousarray(state.lengthening_speed_m_s, dtype=float)
    constants = _kernel_constants(columns, length_m.shape[0])

    def run(rows: slice) -> None:
        active, passive_n, fiber, velocity, pennation = (out[rows] for out in outputs)
        block = constants[:, rows] if constants.shape[1] > 1 else constants
        fiber_pass(length_m[rows], speed_m_s[rows], block, fiber, pennation, velocity, active,
                   passive_n)  # fmt: skip
        # numpy's SIMD arcsin/exp/expm1 (several times faster than libm's, one per element)
        np.arcsin(pennation, out=pennation)
        np.exp(active, out=active)
        if passive:
            np.expm1(passive_n, out=passive_n)
        force_pass(length_m[rows], block, passive, fiber, pennation, velocity, active,
                   passive_n)  # fmt: skip

    run_in_frame_blocks(run, length_m.shape[0])


def columns_capacity(
    columns: MuscleColumns,
    state: GeometryState,
    *,
    passive: bool = True,
    ideal: bool = False,
) -> ForceCapacity:
    """:func:`muscle_capacity` with the muscle constants already stacked.

    Every muscle is evaluated in one pass over the (n, m) frames x muscles, each column
    with its own muscle's constants ((m,) rows, or (n, m) per-frame constants). The
    non-ideal case runs the compiled kernels of :mod:`armrecruit.muscles._capacity_kernel`
    (in frame blocks on threads for long motions): the equations of the module docstring
    and of :mod:`armrecruit.muscles.curves`, with :math:`\\cos\\alpha = (L_{mt} - l_{ts})/l_m`
    off the floor; the results agree with the numpy formulas to 1e-12 relative (the forces
    also to 1e-12 :math:`F_0` near :math:`\\tilde v = -1`, where :math:`f_V` amplifies a
    last-bit difference of the velocity), tested in ``tests/muscles/test_capacity_kernel.py``.

    Parameters
    ----------
    columns : MuscleColumns
        The muscles' constants, in the order (and with the names) of ``state.muscle_names``.
    state : GeometryState
    passive, ideal : bool, keyword-only
        As in :func:`muscle_capacity`.

    Returns
    -------
    ForceCapacity

    Raises
    ------
    InputError
        If the muscle names differ from the geometry's.
    """
    names = columns.names
    check_muscle_names(
        state.muscle_names,
        names,
        what="parameters for muscles",
        fix="give the parameters in the geometry's muscle order",
    )
    if ideal:
        return _ideal_capacity(columns, state)
    shape = np.shape(state.length_m)
    outputs = tuple(np.empty(shape) for _ in range(5))
    _capacity_in_blocks(columns, state, passive, outputs)
    active_force_n, passive_force_n, fiber_length_m, fiber_velocity_m_s, pennation_rad = outputs
    return ForceCapacity(
        active_force_n=active_force_n,
        passive_force_n=passive_force_n,
        fiber_length_m=fiber_length_m,
        fiber_velocity_m_s=fiber_velocity_m_s,
        pennation_rad=pennation_rad,
        muscle_names=names,
    )
