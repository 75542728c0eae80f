"""Motion filtering and dropout bridging, shared by the robot and object trackers."""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np


class ConstantVelocityKalman:
    """A 2-D constant-velocity Kalman filter, state ``[x, y, vx, vy]`` in metres and m/s.

    ``accel_sigma`` (m/s^2) is the white-acceleration noise: pushed boxes start and stop
    within a few frames, so it is generous.
    """

    def __init__(
        self, x: float, y: float, dt: float, accel_sigma: float = 2.0, pos_sigma: float = 0.002
    ) -> None:
        self.dt = dt
        self.state = np.array([x, y, 0.0, 0.0])
        self.cov = np.diag([pos_sigma**2, pos_sigma**2, 0.05**2, 0.05**2])
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        self._f = f
        q1 = np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]]) * accel_sigma**2
        q = np.zeros((4, 4))
        q[np.ix_([0, 2], [0, 2])] = q1
        q[np.ix_([1, 3], [1, 3])] = q1
        self._q = q

    def predict(self) -> np.ndarray:
        """Advance one frame; returns the predicted position."""
        self.state = self._f @ self.state
        self.cov = self._f @ self.cov @ self._f.T + self._q
        return self.state[:2]

    @property
    def position(self) -> np.ndarray:
        """The current position estimate."""
        return self.state[:2]

    def update(self, x: float, y: float, sigma_m: float) -> None:
        """Fuse a position measurement with standard deviation ``sigma_m``."""
        p = self.cov
        a, b, c, d = p[0, 0] + sigma_m**2, p[0, 1], p[1, 0], p[1, 1] + sigma_m**2
        s_inv = np.array([[d, -b], [-c, a]]) / (a * d - b * c)  # 2x2: inverted by hand
        k = p[:, :2] @ s_inv
        self.state = self.state + k @ (np.array([x, y]) - self.state[:2])
        self.cov = p - k @ p[:2, :]


def unwrap_to(angle: float, reference: float, period: float) -> float:
    """``angle`` plus the multiple of ``period`` that brings it closest to ``reference``."""
    if not math.isfinite(angle) or not math.isfinite(reference) or period <= 0:
        return angle
    return angle + period * round((reference - angle) / period)


def bridge_gaps(
    x: np.ndarray,
    y: np.ndarray,
    theta: np.ndarray,
    have: np.ndarray,
    max_gap: int,
    static_tol_m: float,
    theta_period: float = 2 * math.pi,
    excused: np.ndarray | None = None,
    rates_across_hides: bool = True,
) -> np.ndarray:
    """Fill interior gaps in place by interpolation; returns the new valid mask.

    A gap is bridged when it is at most ``max_gap`` frames long, or when the thing is at
    the same place (within ``static_tol_m``) before and after it: a box hidden under a hand
    for two seconds has not moved. Frames marked ``excused`` (something was seen covering
    it) do not count towards a gap's length. ``theta`` is interpolated along the shorter
    way round its ``theta_period`` (near half a period, the way its ends turn). Without
    ``rates_across_hides``, a gap with excused frames is bridged by its chord instead of
    by the rates at its ends. Leading and trailing gaps stay invalid (never extrapolate).
    """
    valid = have.copy()
    idx = np.flatnonzero(have)
    if idx.size < 2:
        return valid
    for a, b in itertools.pairwise(idx):
        gap = b - a - 1
        if gap <= 0:
            continue
        moved = math.hypot(x[b] - x[a], y[b] - y[a])
        unexplained = gap if excused is None else gap - int(excused[a + 1 : b].sum())
        if unexplained > max_gap and moved > static_tol_m:
            continue
        t = np.arange(1, gap + 1) / (gap + 1)
        span = float(b - a)
        # Cubic Hermite with end rates measured over a few frames either side: a robot on
        # an arc stays on it (and keeps turning) through a one-second hide; without them,
        # the chord.
        hide = not rates_across_hides and excused is not None and bool(excused[a + 1 : b].any())
        for arr in (x, y):
            va = None if hide else _end_rate(arr, have, a, -1)
            vb = None if hide else _end_rate(arr, have, b, +1)
            arr[a + 1 : b] = _hermite(arr[a], arr[b], va, vb, span, t)
        if math.isfinite(theta[a]) and math.isfinite(theta[b]):
            wa = None if hide else _end_rate(theta, have, a, -1, theta_period)
            wb = None if hide else _end_rate(theta, have, b, +1, theta_period)
            tb = _turn_way(
                theta[a], unwrap_to(theta[b], theta[a], theta_period), wa, wb, theta_period
            )
            theta[a + 1 : b] = _hermite(theta[a], tb, wa, wb, span, t)
        valid[a + 1 : b] = True
    return valid


# A turn within this fraction of a period of half a period (15 degrees of a robot's full
# turn) is about as long either way round: the short way is a guess.
_HALF_TURN_TIE = 1 / 24
# End rates (rad/frame) below this are noise, not a turn under way.
_TURNING_RAD_PER_FRAME = math.radians(0.5)


def _turn_way(ta: float, tb: float, wa: float | None, wb: float | None, period: float) -> float:
    """``tb`` (the short way from ``ta``) or a period the other way round, for a turn
    near half a period: a robot turning half round under a hand shows neither way, but
    one seen still turning as it went under or came out turned that way."""
    turn = tb - ta
    if abs(turn) < period * (0.5 - _HALF_TURN_TIE):
        return tb
    rate = (wa or 0.0) + (wb or 0.0)
    if abs(rate) < _TURNING_RAD_PER_FRAME or rate * turn > 0:
        return tb
    return tb - math.copysign(period, turn)


def _hermite(
    pa: float, pb: float, va: float | None, vb: float | None, span: float, t: np.ndarray
) -> np.ndarray:
    """Cubic Hermite from ``pa`` to ``pb`` over ``span`` frames at fractions ``t``; a
    missing end rate (per frame) is the chord's."""
    chord = (pb - pa) / span
    va = chord if va is None else va
    vb = chord if vb is None else vb
    h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t
    h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
    return h00 * pa + h10 * span * va + h01 * pb + h11 * span * vb


def _end_rate(
    arr: np.ndarray,
    have: np.ndarray,
    at: int,
    direction: int,
    period: float | None = None,
    baseline: int = 6,
) -> float | None:
    """Per-frame rate at the gap end ``at`` from the frame ``baseline`` further out, if every
    frame between was seen; an angle's difference is taken the short way round ``period``."""
    other = at + direction * baseline
    if (
        not 0 <= other < len(arr)
        or not have[other]
        or not have[at + direction * np.arange(1, baseline)].all()
    ):
        return None
    diff = float(arr[at] - arr[other])
    if not math.isfinite(diff):
        return None
    if period is not None:
        diff = (diff + period / 2) % period - period / 2
    return diff / (at - other)


def smooth_runs(theta: np.ndarray, have: np.ndarray, window: int) -> None:
    """Savitzky-Golay (order 2) smoothing of an angle, in place, within each run of ``have``.

    Angles are unwrapped first; runs shorter than the window are left as measured.
    """
    if window < 3:
        return
    window |= 1
    idx = np.flatnonzero(have)
    if idx.size < window:
        return
    breaks = np.flatnonzero(np.diff(idx) > 1)
    for run in np.split(idx, breaks + 1):
        if run.size >= window:
            seg = np.unwrap(theta[run])
            theta[run] = savgol_quadratic(seg, window)


# ``scipy.signal.savgol_filter`` (mode "interp") for the one case the trackers use: 1-D
# float64, order 2, no derivative. The same operations in the same order (scipy.linalg's
# least squares, ndimage's convolution, its edge polynomials), so the same bits, which
# tests/compiler/test_savgol.py checks: importing scipy.signal means importing
# scipy.stats too, most of a second of ``lfdc compile``'s start on a fast machine.
_SAVGOL_ORDER = 2  # a heading's quadratic trend over the window


@functools.cache
def _savgol_coeffs(window: int) -> np.ndarray:
    """``scipy.signal.savgol_coeffs(window, 2)`` for an odd ``window``."""
    from scipy.linalg import lstsq

    half = window // 2
    x = np.arange(-half, window - half, dtype=np.float64)[::-1]  # reversed: a convolution
    a = x ** np.arange(_SAVGOL_ORDER + 1, dtype=np.float64).reshape(-1, 1)
    y = np.zeros(_SAVGOL_ORDER + 1)
    y[0] = 1.0
    coeffs, _, _, _ = lstsq(a, y, cond=np.finfo(np.float64).eps * max(a.shape))
    coeffs.setflags(write=False)
    return coeffs


def _edge_fit(values: np.ndarray, start: int, stop: int) -> np.ndarray:
    """The order-2 least-squares polynomial through ``values`` (one window), evaluated at
    window offsets ``start..stop``: ``scipy.signal``'s ``_fit_edge`` for 1-D input."""
    from scipy.linalg import lstsq

    n = values.shape[0]
    x = np.arange(0, n, dtype=np.float64)
    powers = np.arange(_SAVGOL_ORDER + 1, dtype=np.float64)[::-1]
    lhs = x[:, None] ** powers[None, :]
    scale = np.sqrt(np.sum(lhs * lhs, axis=0))
    lhs /= scale
    c, _, _, _ = lstsq(lhs, values.reshape(n, -1), cond=n * np.finfo(np.float64).eps)
    c = (c.T / scale).T
    at = np.arange(start, stop, dtype=np.float64).reshape(-1, 1)
    out = np.zeros_like(at)
    for j in range(c.shape[0]):
        out = out * at + c[j, ...]
    return out.reshape(-1)


def savgol_quadratic(x: np.ndarray, window: int) -> np.ndarray:
    """``scipy.signal.savgol_filter(x, window, 2)``, bit for bit, for 1-D float64 ``x``
    and an odd ``window`` no longer than ``x``."""
    from scipy.ndimage import convolve1d

    x = np.asarray(x, dtype=np.float64)
    if window % 2 == 0 or not _SAVGOL_ORDER < window <= x.shape[0]:
        raise ValueError(f"window {window} must be odd, above 2 and at most {x.shape[0]}")
    y = convolve1d(x, _savgol_coeffs(window), mode="constant")
    half, n = window // 2, x.shape[0]
    y[:half] = _edge_fit(x[:window], 0, half)
    y[n - half :] = _edge_fit(x[n - window :], window - half, window)
    return y
