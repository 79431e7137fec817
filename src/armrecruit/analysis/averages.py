"""Averages over the frames of a motion, weighting each frame by the time it stands for."""

from __future__ import annotations

import numpy as np

from armrecruit.errors import InputError

__all__ = ["add_rows", "frame_weights_s", "time_average", "uniform_sampling"]

# Frame intervals within this fraction of each other count as uniform sampling: absorbs
# the rounding of times printed with 8 decimals (0.00833333 s in OpenSim's arm26 .mot file
# makes its 120 Hz intervals differ by 1.2e-6 of an interval).
_UNIFORM_RTOL = 1e-5


def frame_weights_s(time_s: np.ndarray) -> np.ndarray:
    """Time each frame stands for, s: half the interval to each neighbour.

    Parameters
    ----------
    time_s : ndarray, shape (n,)
        Strictly increasing frame times, s.

    Returns
    -------
    ndarray, shape (n,)
        Weights that add up to ``time_s[-1] - time_s[0]`` (one frame: 0).
    """
    time_s = np.asarray(time_s, dtype=float)
    if time_s.size < 2:
        return np.zeros(time_s.shape)
    half = 0.5 * np.diff(time_s)
    weights = np.zeros(time_s.shape)
    weights[:-1] += half
    weights[1:] += half
    return weights


def time_average(values: np.ndarray, time_s: np.ndarray) -> np.ndarray:
    """Average of sampled values over the motion, weighting each frame by its time.

    Each frame stands for the time from halfway to its previous frame to halfway to its
    next one, as in :func:`frame_weights_s`, and the first and last frames also for half an
    interval beyond the ends (the same half interval as on their inner side), so every
    frame of a uniformly sampled motion has the same weight. The result is therefore:

    - uniform sampling (intervals equal within a relative 1e-5): exactly the mean over
      the frames, ``values.mean(axis=0)``: the study's Table 2 "Avg" over its 121 frames;
    - non-uniform sampling: the time average of the values held over each frame's time, so
      densely sampled stretches do not count more than sparsely sampled ones.

    The weights vary continuously with the frame times, so the two cases meet: a nearly
    uniform motion gives nearly the frame mean. (Plain trapezoid weights, whose end frames
    count half, would move even a uniform motion's averages away from the frame mean by
    about ``(ends - mean) / n``.)

    Parameters
    ----------
    values : ndarray, shape (n,) or (n, c)
        Values per frame (rows).
    time_s : ndarray, shape (n,)
        Strictly increasing frame times, s.

    Returns
    -------
    ndarray, shape () or (c,)
        The average of each column; for one frame, its values.
    """
    values = np.asarray(values, dtype=float)
    time_s = np.asarray(time_s, dtype=float)
    if values.shape[:1] != time_s.shape:
        raise InputError(
            f"expected one row of values per frame time; found {values.shape[0]} rows for "
            f"{time_s.size} times; fix: pass values of shape (n,) or (n, c) with n times"
        )
    if time_s.size == 0:
        raise InputError("expected at least one frame; found none; fix: pass a motion")
    if time_s.size < 2:
        return values.mean(axis=0)
    if uniform_sampling(time_s):
        return values.mean(axis=0)
    interval = np.diff(time_s)
    weights = frame_weights_s(time_s)
    weights[0] += 0.5 * interval[0]
    weights[-1] += 0.5 * interval[-1]
    return np.tensordot(weights, values, axes=(0, 0)) / weights.sum()


def uniform_sampling(time_s: np.ndarray) -> bool:
    """Whether the frame intervals are equal within a relative 1e-5 (then
    :func:`time_average` is the frame mean, ``values.mean(axis=0)``)."""
    interval = np.diff(np.asarray(time_s, dtype=float))
    if interval.size == 0:
        return True
    return bool(np.all(np.abs(interval - interval[0]) <= _UNIFORM_RTOL * abs(interval[0])))


def add_rows(total: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``total`` plus the rows of ``values`` (n, c), added one row after the other.

    The sum of a C-ordered (n, c >= 2) array over axis 0 (``values.sum(axis=0)``, and so
    ``values.mean(axis=0) * n``) adds its rows in order, so adding the blocks of a motion
    with this function gives bitwise that sum (``tests/analysis/test_averages_blocks.py``);
    the streaming file path (:func:`armrecruit.pipeline.analyze_to_files`) averages so.
    """
    return np.add.reduce(np.concatenate([total[np.newaxis], values], axis=0), axis=0)
