"""Filtering and statistics on signals with known answers; atomic writes."""

from __future__ import annotations

import numpy as np
import pytest

from pantocli.io.writers import atomic_write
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
