"""The streaming file path averages block by block (``analysis.averages.add_rows``): the
sums of the blocks, added row after row, are bitwise the whole array's ``sum(axis=0)`` and so
its time average (``time_average``, uniform sampling) for every block size."""

from __future__ import annotations

import numpy as np
import pytest

from armrecruit.analysis.averages import add_rows, time_average, uniform_sampling


@pytest.mark.parametrize("n_columns", [2, 7, 29])
@pytest.mark.parametrize("block", [1, 7, 700, 65_536])
def test_block_sums_are_the_whole_sum(n_columns, block):
    rng = np.random.default_rng(n_columns * block)
    n = 100_003
    values = rng.standard_normal((n, n_columns)) * rng.uniform(0, 1e3, (n, 1))
    total = np.zeros(n_columns)
    for start in range(0, n, block):
        total = add_rows(total, values[start : start + block])
    assert np.array_equal(total, values.sum(axis=0))
    time_s = np.arange(n) / 1000.0
    assert uniform_sampling(time_s)
    assert np.array_equal(total / n, time_average(values, time_s))


def test_uniform_sampling():
    assert uniform_sampling(np.array([0.0]))
    assert not uniform_sampling(np.array([0.0, 1.0, 3.0]))
    assert uniform_sampling(np.round(np.arange(1000) / 120.0, 8))
