"""The trackers' Savitzky-Golay smoothing equals scipy.signal's, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from lfdc.compiler.vision.filters import savgol_quadratic


@pytest.mark.parametrize("window", [3, 5, 7, 9, 11, 15, 21, 31])
@pytest.mark.parametrize("length", [31, 32, 57, 400])
def test_savgol_quadratic_is_scipys_bit_for_bit(window: int, length: int) -> None:
    from scipy.signal import savgol_filter  # here: its import is a second at collection

    rng = np.random.default_rng(window * 1000 + length)
    # A heading's shape: an unwrapped drift with measurement noise, and a plain ramp.
    for x in (np.cumsum(rng.normal(0, 0.05, length)) + 40.0, np.linspace(-3, 9, length)):
        ours = savgol_quadratic(x, window)
        theirs = savgol_filter(x, window, 2)
        assert ours.dtype == theirs.dtype
        assert np.array_equal(ours.view(np.uint64), theirs.view(np.uint64))


def test_a_window_that_cannot_fit_is_refused() -> None:
    with pytest.raises(ValueError, match="window"):
        savgol_quadratic(np.zeros(5), 7)
    with pytest.raises(ValueError, match="window"):
        savgol_quadratic(np.zeros(9), 4)
