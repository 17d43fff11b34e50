"""The tools of the self-convergence study (cosim/studies/time_order.py; issue 19 item 2): the
peak of the BDF2 interpolant, the node crossings and the window ends forced onto them, and the
differences of histories on common window ends."""

import math

import h5py
import numpy as np
import pytest

from components.bodies.kinematics import Kinematics
from cosim.run import run_scenario
from cosim.scenario import load_scenario
from cosim.studies.time_order import (QUIET, WindowEnds, differences, interpolant_peak,
                                      matching_spacing, nested_ends, node_crossings, peak_at)

PEAK_K, WIDTH_S = 50.0, 0.4  # a temperature bump T0 + PEAK_K exp(-((t - t*) / WIDTH_S)^2)


def bump(t: np.ndarray, centre: float) -> np.ndarray:
    """Two contact nodes' temperatures (K) at the times t (s): the bump and a cooler copy."""
    shape = PEAK_K * np.exp(-(((t - centre) / WIDTH_S) ** 2))
    return np.stack([293.15 + shape, 293.15 + 0.5 * shape], axis=1)


def test_interpolant_peak_removes_the_sampling_alias():
    """A smooth temperature peak between window ends (dt = 20 ms, 40 offsets of the peak within a
    window): the sampled peak (max over window ends, as summary.json's) is off by up to
    (dt/2)^2 |T''| / 2 = 0.0312 K (measured 0.0312 K), the BDF2 interpolant's peak by at most
    8.8e-5 K (measured; 5.5e-6 K at dt = 10 ms, O(dt^4) at a smooth peak), asserted below
    2.6e-4 K and 100x below the sampled alias (measured 356x). Planted fault: interpolant_peak
    returning the largest sample (caught: 0.0312 K)."""
    dt = 0.02
    t = np.arange(0.0, 3.0 + dt / 2, dt)
    sampled, interpolated = [], []
    for offset in np.linspace(0.0, dt, 40, endpoint=False):
        T = bump(t, 1.5 + offset)
        sampled.append(PEAK_K + 293.15 - T.max())
        interpolated.append(abs(PEAK_K + 293.15 - interpolant_peak(t, T)))
    assert max(sampled) > 0.02, max(sampled)
    assert max(interpolated) < 2.6e-4, max(interpolated)
    assert max(interpolated) < max(sampled) / 100


def test_interpolant_peak_is_exact_on_a_parabola_and_keeps_end_maxima():
    """The vertex of a concave parabola is found to 1e-9 K from uneven window ends; a maximum on
    the first or last window end (a still-heating contact) is that sample, not an extrapolation."""
    t = np.array([0.0, 0.3, 0.5, 0.9, 1.0])
    parabola = 400.0 - 30.0 * (t - 0.42) ** 2
    rising = 300.0 + 10.0 * t
    assert interpolant_peak(t, np.stack([parabola, rising - 20.0], 1)) == pytest.approx(400.0, abs=1e-9)
    assert interpolant_peak(t, rising[:, None]) == rising[-1]
    assert interpolant_peak(t[:2], rising[:2, None]) == rising[1]


def test_node_crossings_are_where_x_is_a_whole_number_of_spacings():
    """Sinusoidal motion (A = 5 mm, 0.5 Hz, slide from 1.5 s, to 6 s), spacing 0.25 mm: the 179
    times with X(t) = k s, |k| <= 20 (k = 1..20 to the first reversal at 2 s, then 40 in each of
    the four strokes, the last ending on t_end, excluded), each on a clock tick and within the
    tick's travel (|V| 1 us = 1.6e-8 m) of k s, the reversals among them; triangular motion is
    refused."""
    k = Kinematics(t_press=0.5, t_slide=1.5, amplitude=5e-3, frequency=0.5)
    s = 0.25e-3
    times = node_crossings(k, s, 6.0)
    assert len(times) == 179 and times == sorted(times) and 1.5 < times[0] and times[-1] < 6.0
    off = [abs(k.X(t) - s * round(k.X(t) / s)) for t in times]
    assert max(off) <= 1.6e-8, max(off)
    assert all(round(t * 1e6) == pytest.approx(t * 1e6, abs=1e-6) for t in times)
    assert {2.0, 3.0, 4.0, 5.0} <= {round(t, 6) for t in times}
    with pytest.raises(ValueError, match="sinusoidal"):
        node_crossings(Kinematics(t_press=0.5, t_slide=1.5, amplitude=5e-3, frequency=0.5,
                                  motion="triangular"), s, 6.0)


def write_interface(path, xs, xb):
    with h5py.File(path, "w") as f:
        f["interface/slider/x"], f["interface/base/x"] = xs, xb


def test_matching_spacing_only_for_coinciding_uniform_node_lines(tmp_path):
    """The spacing where both bodies' contact node lines lie on one uniform grid over the swept
    range; None for a shifted or a coarser base, or an uneven slider."""
    path = tmp_path / "results.h5"
    xs, grid = np.linspace(-5e-3, 5e-3, 21), np.linspace(-12e-3, 12e-3, 49)
    cases = [(np.tile(xs, 3), grid, 0.5e-3),  # 3D: one x per node, node lines across z
             (xs, grid + 0.1e-3, None), (xs, grid[::2], None),
             (np.sort(np.r_[xs[:-1], 4.8e-3]), grid, None)]
    for slider, base, expected in cases:
        write_interface(path, slider, base)
        found = matching_spacing(tmp_path, 5e-3)
        assert found == (pytest.approx(expected) if expected else None)


def test_histories_differ_on_the_common_window_ends_only():
    """A history's difference is taken on the window ends every run has: an offset only at the
    ends of the finer run's extra windows does not count; final values compare directly."""
    coarse = {"t": np.array([0.02, 0.04]), "T": np.array([[1.0], [2.0]]), "h": 1.0}
    fine = {"t": np.array([0.01, 0.02, 0.03, 0.04]), "T": np.array([[9.0], [1.5], [9.0], [2.0]]),
            "h": 1.25}
    assert differences([coarse, fine], "T") == [0.5]
    assert differences([coarse, fine], "h") == [0.25]


def test_nested_ends_halve_every_window_of_the_coarsest_rung():
    """Between the events 0, 30, 55 ticks at a coarsest Δt of 20 ticks: 2 + 2 windows at 20
    ticks (15 and 12.5 long), each split in two at 10 and in four at 5 ticks, every end of a
    rung among the next rung's (the master's own plan puts 3 windows of 8.3 ticks between 30 and
    55 at 10 ticks); a Δt that is not a power-of-2 fraction of the coarsest is refused."""
    events = [0, 30, 55]
    rungs = [nested_ends(events, 20, dt) for dt in (20, 10, 5)]
    assert rungs[0] == [15, 30, 42, 55]
    assert rungs[1] == [8, 15, 22, 30, 36, 42, 49, 55]
    assert len(rungs[2]) == 16 and all(set(a) <= set(b) for a, b in zip(rungs, rungs[1:]))
    with pytest.raises(ValueError, match="not a power of 2"):
        nested_ends(events, 20, 6)


def window_ends_run(tmp_path, dt: float, extra) -> tuple[np.ndarray, np.ndarray]:
    """Window ends and lengths (s) of the 2D scene at level 0 to 1.6 s at ``dt`` (s) with
    :class:`WindowEnds` at ``extra`` and the end, on the rungs of a ladder from 20 ms."""
    scenario = load_scenario("scenarios/reference.toml", [
        "mesh.level=0", f"coupling.dt={dt}", "loading.t_end=1.6", *QUIET])
    run_scenario(scenario, tmp_path / f"run{dt}", observers=(WindowEnds((*extra, 1.6), 0.02),))
    with h5py.File(tmp_path / f"run{dt}" / "results.h5") as f:
        return f["windows/t"][:], f["windows/dt"][:]


def test_window_ends_put_windows_on_the_given_times_and_halve_them(tmp_path):
    """Runs at 20 and 10 ms with :class:`WindowEnds` at two times off the 20 ms grid end windows
    exactly there, no window longer than Δt, and the 10 ms run has every window of the 20 ms run
    split in two halves (to a clock tick): a halving ladder. Planted fault: the master's own
    plan between the ends (equal windows of at most Δt up to each event) put 3 windows of
    8.27 ms in the 24.8 ms between the two times at 10 ms, 2 of 12.4 ms at 20 ms (caught: 162
    windows at 10 ms, not 2 x 82)."""
    extra = (1.5123, 1.5371)
    (t1, dt1), (t2, dt2) = (window_ends_run(tmp_path, dt, extra) for dt in (0.02, 0.01))
    for t, dt, limit in ((t1, dt1, 0.02), (t2, dt2, 0.01)):
        assert all(np.any(np.abs(t - e) < 1e-9) for e in extra)
        assert np.all(dt <= limit + 1e-12) and math.isclose(t[-1], 1.6)
    assert len(t2) == 2 * len(t1)
    assert np.allclose(t2[1::2], t1, atol=1e-9)
    assert np.allclose(dt2[::2] + dt2[1::2], dt1, atol=1e-9)
    assert np.max(np.abs(dt2[::2] - dt2[1::2])) <= 1.01e-6


def test_peak_at_names_the_window_end_and_node_of_the_largest_sample():
    """The largest sample's window end and node (x, z; z None in 2D), and whether it is the last
    window end; the docs' sentence says "in every run" only where every run agrees."""
    from cosim.studies.convergence import _peak_place

    t = np.array([0.1, 0.2, 0.3])
    T = np.array([[300.0, 301.0], [302.0, 304.0], [303.0, 303.5]])
    x, z = np.array([1e-3, 2e-3]), np.array([0.0, 5e-4])
    assert peak_at(t, T, x, z) == {"t_s": 0.2, "last": False, "x_m": 2e-3, "z_m": 5e-4}
    assert peak_at(t, T[:, :1], x[:1], None) == {"t_s": 0.3, "last": True, "x_m": 1e-3,
                                                  "z_m": None}
    same = [peak_at(t, T, x, z)] * 2
    assert _peak_place(same) == ("at x = 2 mm, z = 0.5 mm in every run, t = 0.2 s in every run "
                                 "(not the last window end)")
    assert _peak_place([same[0], peak_at(t, T[:, :1], x[:1], None)]) == (
        "at x = 2 mm, z = 0.5 mm; x = 1 mm, t = 0.2, 0.3 s (the last window end in 1 of 2 runs)")


def test_kink_lines_compare_every_ladder_with_its_equal_window_twin():
    """docs/accuracy.md's verdict on the node-crossing diagnostic (with the linear interface map)
    names each of its ladders against the linear map's equal-window ladder of the same Δt, with
    their window counts, and says whether the kinks account for a shortfall below 1.9 (planted:
    only the first ladder compared, as before the study ran the diagnostic on both: the
    10-1.25 ms sentence is missing); the linear map's ladders are set against the scene's own
    (the averaged map's)."""
    from cosim.studies.convergence import MUST_KEYS, _kink_lines

    dts = [0.02, 0.01, 0.005, 0.0025, 0.00125]

    def rec(windows, lows):
        return {"windows": windows, "ladders": [
            {"dts_s": dts[k:k + 4], "orders": {**dict.fromkeys(MUST_KEYS, 2.1),
                                               "peak_T_slider": low}}
            for k, low in enumerate(lows)]}

    found = {"3d": rec([95, 190, 380, 760, 1520], [2.02, 1.95]),
             "3d-linear": rec([95, 190, 380, 760, 1520], [1.89, 1.89]),
             "3d-crossings": rec([100, 200, 400, 800, 1600], [2.01, 1.85])}
    text = " ".join(_kink_lines(found, {"3d": "coarse 3D scene"}))
    assert ("3D (20–2.5 ms, 100, 200, 400, 800 windows against 95, 190, 380, 760): " in text
            and "3D (10–1.25 ms, 200, 400, 800, 1600 windows against 190, 380, 760, 1520): " in text)
    first, second = text.split("3D (20–2.5 ms")[1].split("3D (10–1.25 ms")
    assert "peak T slider 2.01 (equal windows 1.89)" in first
    assert "so the kinks account for the shortfall below 1.9 there" in first
    assert "so the kinks do not account for the shortfall below 1.9 there" in second
    assert "3D (20, 10, 5, 2.5 ms): wear slider 2.1 (averaged 2.1)" in text
    assert "peak T slider 1.89 (averaged 2.02)" in text and "peak T slider 1.89 (averaged 1.95)" in text
