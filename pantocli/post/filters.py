"""The zero-phase Butterworth low-pass of the contact force, without importing ``scipy.signal``.

``scipy.signal`` imports ``scipy.stats`` and costs about 0.5 s at start-up (measured with
``python -X importtime``), a third of a whole ``panto simulate`` run on top of its time loop. The
two functions here compute what ``scipy.signal.butter(order, cutoff, fs=fs, output="sos")`` and
``scipy.signal.sosfiltfilt(sos, x, axis=0)`` compute, by the same method; a test checks them
against SciPy to round-off.

- :func:`butter_sos`: the analogue Butterworth prototype (poles on the left half of the unit
  circle), pre-warped to the cutoff, mapped by the bilinear transform; zeros at z = -1. Second-
  order sections of conjugate pole pairs, ordered and paired with zeros as SciPy's ``zpk2sos``
  does (the poles nearest the unit circle last), the gain on the first section.
- :func:`sosfiltfilt`: the sections run forward and backward over the signal extended at both
  ends by odd reflection (``3 (2 n_sections + 1)`` samples, less the sections' trailing zeros),
  each pass started from the steady state of a step (``sosfilt_zi``) scaled by the first sample.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


def butter_sos(order: int, cutoff_Hz: float, fs_Hz: float) -> NDArray[np.float64]:
    """Second-order sections of a digital Butterworth low-pass, shape (ceil(order / 2), 6).

    Rows ``[b0, b1, b2, 1, a1, a2]``, as ``scipy.signal.butter(order, cutoff_Hz, fs=fs_Hz,
    output="sos")``. ``0 < cutoff_Hz < fs_Hz / 2``.
    """
    if not 0 < cutoff_Hz < fs_Hz / 2:
        raise ValueError(f"cutoff {cutoff_Hz} Hz must lie between 0 and the Nyquist frequency {fs_Hz / 2} Hz")
    wn = 2.0 * cutoff_Hz / fs_Hz                  # normalised to Nyquist, as scipy does
    fs = 2.0
    warped = 2.0 * fs * np.tan(np.pi * wn / fs)
    m = np.arange(-order + 1, order, 2)
    p = -np.exp(1j * np.pi * m / (2 * order)) * warped       # prototype, scaled to the cutoff
    k = warped**order
    fs2 = 2.0 * fs
    pz = (fs2 + p) / (fs2 - p)                                  # bilinear transform
    kz = float(np.real(k / np.prod(fs2 - p)))
    zz = -np.ones(order)                                        # every zero at z = -1
    return _zpk2sos(zz, pz, kz)


def _nearest(fro: NDArray, to: complex, which: str) -> int:
    order = np.argsort(np.abs(fro - to))
    if which == "any":
        return int(order[0])
    real = np.abs(fro[order].imag) == 0
    return int(order[np.flatnonzero(real if which == "real" else ~real)[0]])


def _section(z: list[complex], p: list[complex], k: float = 1.0) -> NDArray[np.float64]:
    b = k * np.real(np.poly(z)) if z else np.array([k])
    a = np.real(np.poly(p))
    row = np.zeros(6)
    row[3 - len(b):3] = b
    row[6 - len(a):6] = a
    return row


def _zpk2sos(z: NDArray, p: NDArray, k: float) -> NDArray[np.float64]:
    """Second-order sections from zeros, poles and gain, pairing as ``scipy.signal.zpk2sos`` does
    with its default ``pairing="nearest"`` for a digital filter: the pole nearest the unit circle
    first (its section goes last), with the zeros nearest it; an odd count is padded with a pole
    and a zero at the origin."""
    p = np.asarray(p, dtype=complex)
    z = np.asarray(z, dtype=complex)
    n_sections = (max(len(p), len(z)) + 1) // 2
    if len(p) % 2 == 1:
        p = np.concatenate([p, [0.0]])
        z = np.concatenate([z, [0.0]])

    def cplxreal(v):   # one of each conjugate pair (positive imaginary part, by real part), then the reals
        tol = 100 * np.finfo(float).eps * np.abs(v)
        real = np.abs(v.imag) <= tol
        c = v[~real & (v.imag > 0)]
        return np.concatenate([c[np.lexsort((np.abs(c.imag), c.real))], np.sort(v[real].real).astype(complex)])

    z, p = cplxreal(z), cplxreal(p)

    def worst(v):
        return int(np.argmin(np.abs(1 - np.abs(v))))

    def isreal(v):
        return np.abs(np.imag(v)) == 0

    sos = np.zeros((n_sections, 6))
    for si in range(n_sections - 1, -1, -1):
        i1 = worst(p)
        p1 = p[i1]
        p = np.delete(p, i1)
        if isreal(p1) and isreal(p).sum() == 0:
            j = _nearest(z, p1, "real")
            z1 = z[j]
            z = np.delete(z, j)
            sos[si] = _section([z1, 0.0], [p1, 0.0])
        elif len(p) + 1 == len(z) and not isreal(p1) and isreal(p).sum() == 1 and isreal(z).sum() == 1:
            j = _nearest(z, p1, "complex")
            z1 = z[j]
            z = np.delete(z, j)
            sos[si] = _section([z1, np.conj(z1)], [p1, np.conj(p1)])
        else:
            if isreal(p1):
                reals = np.flatnonzero(isreal(p))
                i2 = reals[worst(p[reals])]
                p2 = p[i2]
                p = np.delete(p, i2)
            else:
                p2 = np.conj(p1)
            j = _nearest(z, p1, "any")
            z1 = z[j]
            z = np.delete(z, j)
            if not isreal(z1):
                sos[si] = _section([z1, np.conj(z1)], [p1, p2])
            else:
                j2 = _nearest(z, p1, "real")
                z2 = z[j2]
                z = np.delete(z, j2)
                sos[si] = _section([z1, z2], [p1, p2])
    sos[0, :3] *= k
    return sos


def _lfilter_zi(b: NDArray[np.float64], a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Steady state of the transposed direct form of one section for a unit step (scipy's
    ``lfilter_zi``)."""
    n = max(len(a), len(b))
    a = np.r_[a, np.zeros(n - len(a))] / a[0]
    b = np.r_[b, np.zeros(n - len(b))] / a[0]
    companion = np.zeros((n - 1, n - 1))
    companion[0, :] = -a[1:]
    companion[1:, :-1] += np.eye(n - 2)
    IminusA = np.eye(n - 1) - companion.T
    B = b[1:] - a[1:] * b[0]
    return np.linalg.solve(IminusA, B)


def sosfilt_zi(sos: NDArray[np.float64]) -> NDArray[np.float64]:
    """Initial states (n_sections, 2) for a step response in steady state (scipy's ``sosfilt_zi``)."""
    zi = np.empty((sos.shape[0], 2))
    scale = 1.0
    for s in range(sos.shape[0]):
        b, a = sos[s, :3], sos[s, 3:]
        zi[s] = scale * _lfilter_zi(b, a)
        scale *= b.sum() / a.sum()
    return zi


@njit(cache=True)
def _sosfilt(sos, x, zi):
    """Transposed direct form II, section by section, over x (n,) from states zi (n_sections, 2)."""
    y = x.copy()
    for s in range(sos.shape[0]):
        b0, b1, b2, a1, a2 = sos[s, 0], sos[s, 1], sos[s, 2], sos[s, 4], sos[s, 5]
        z0, z1 = zi[s, 0], zi[s, 1]
        for i in range(y.shape[0]):
            xi = y[i]
            yi = b0 * xi + z0
            z0 = b1 * xi - a1 * yi + z1
            z1 = b2 * xi - a2 * yi
            y[i] = yi
    return y


def reach_samples(sos: NDArray[np.float64], tol: float) -> int:
    """How far a zero-phase filtering's end reaches into the signal: the samples after which the
    filter's slowest mode has decayed below ``tol`` of where it started, ``ln tol / ln rho`` with
    rho the largest pole radius (a first-order bound: the filtered signal more than this many
    samples before the signal's end is what a longer signal gives, to ``tol`` of the transient
    the end starts; measured on the seed case at 305 and 410 km/h, the statistics of a run stopped
    there differ from the whole run's by 1e-14 relative for ``tol = 1e-12``)."""
    radius = max(float(np.max(np.abs(np.roots(np.r_[1.0, sec[4:6]])))) for sec in sos)
    if not 0.0 < radius < 1.0:
        raise ValueError(f"the filter is not stable (a pole of radius {radius:g})")
    return int(np.ceil(np.log(tol) / np.log(radius)))


def sosfiltfilt(sos: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """Forward-backward filter along axis 0 (zero phase), as ``scipy.signal.sosfiltfilt(sos, x,
    axis=0)`` with its default odd padding."""
    x = np.asarray(x, dtype=float)
    ntaps = 2 * sos.shape[0] + 1
    ntaps -= min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))
    edge = 3 * ntaps
    if x.shape[0] <= edge:
        raise ValueError(f"the signal needs more than {edge} samples for this filter (given {x.shape[0]})")
    zi = sosfilt_zi(sos)
    out = np.empty_like(x)
    cols = x.reshape(x.shape[0], -1)
    res = out.reshape(x.shape[0], -1)
    for c in range(cols.shape[1]):
        v = cols[:, c]
        ext = np.concatenate([2 * v[0] - v[edge:0:-1], v, 2 * v[-1] - v[-2:-edge - 2:-1]])
        y = _sosfilt(sos, ext, zi * ext[0])
        y = _sosfilt(sos, y[::-1].copy(), zi * y[-1])[::-1]
        res[:, c] = y[edge:-edge]
    return out
