"""Filtering and statistics on signals with known answers; atomic writes."""

from __future__ import annotations

import numpy as np
import pytest

from pantocli.io.writers import _CSV_ROWS, atomic_write, write_csv
from pantocli.post.statistics import lowpass


def test_filter_zero_phase_and_cutoff():
    dt = 1e-3
    t = np.arange(0, 20, dt)
    slow = np.sin(2 * np.pi * 2.0 * t)
    out = lowpass(slow, dt, 20.0, 6)
    mid = slice(2000, -2000)
    assert np.max(np.abs(out[mid] - slow[mid])) < 1e-3          # passband: no phase shift, no loss
    at_cut = lowpass(np.sin(2 * np.pi * 20.0 * t), dt, 20.0, 6)
    gain = np.std(at_cut[mid]) / np.std(np.sin(2 * np.pi * 20.0 * t)[mid])
    assert gain == pytest.approx(0.5, abs=0.01)                  # |H|^2 at the cutoff: -6.02 dB
    fast = lowpass(np.sin(2 * np.pi * 60.0 * t), dt, 20.0, 6)
    assert np.std(fast[mid]) < 1e-5                              # 12th-order roll-off


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "x.csv"

    def broken(fh):
        fh.write("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(target, broken)
    assert not target.exists() and list(tmp_path.iterdir()) == []
    atomic_write(target, lambda fh: fh.write("a,b\n"))
    assert target.read_text() == "a,b\n"


def test_columns_csv_is_written_in_blocks_as_one_text(tmp_path):
    """The time histories are formatted a block of rows at a time; the file is the text the whole
    table gives at once (``%.9g``), across block boundaries, NaN and huge values included."""
    n = 2 * _CSV_ROWS + 17
    rng = np.random.default_rng(3)
    cols = {"time_s": np.arange(n) * 1e-3, "x": rng.normal(size=n) * 1e6, "y": rng.normal(size=n) * 1e-9}
    cols["y"][_CSV_ROWS] = np.nan
    expected = "time_s,x,y\n" + "".join(f"{a:.9g},{b:.9g},{c:.9g}\n" for a, b, c in
                                           zip(cols["time_s"], cols["x"], cols["y"], strict=True))
    text = write_csv(tmp_path / "t.csv", cols).read_text()
    assert text == expected
    assert text.count("\n") == n + 1


def test_filter_equals_scipy_signal():
    """post.filters computes what scipy.signal.butter + sosfiltfilt compute (same method): the
    sections and the filtered signal agree to round-off (1e-11 relative; seen 2e-13), for even
    and odd orders and cutoffs near and far from Nyquist."""
    from scipy import signal

    from pantocli.post.filters import butter_sos, sosfiltfilt

    x = np.random.default_rng(0).normal(size=(3000, 2)).cumsum(axis=0)
    for order in range(1, 13):
        for cutoff, fs in ((20.0, 1000.0), (5.0, 100.0), (20.0, 50.0)):
            ref = signal.butter(order, cutoff, fs=fs, output="sos")
            sos = butter_sos(order, cutoff, fs)
            assert sos.shape == ref.shape
            assert np.max(np.abs(sos - ref)) <= 1e-11 * np.max(np.abs(ref))
            y, yr = sosfiltfilt(sos, x), signal.sosfiltfilt(ref, x, axis=0)
            assert np.max(np.abs(y - yr)) <= 1e-11 * np.max(np.abs(yr))


def test_filter_refuses_a_cutoff_above_nyquist_and_short_signals():
    from pantocli.post.filters import butter_sos, sosfiltfilt

    with pytest.raises(ValueError, match="Nyquist"):
        butter_sos(6, 600.0, 1000.0)
    with pytest.raises(ValueError, match="samples"):
        sosfiltfilt(butter_sos(6, 20.0, 1000.0), np.ones(15))
