"""Coulomb friction with stick and slip (issue 12, components/structural/coulomb.py): Cattaneo-Mindlin
partial slip of a cylinder on a flat, gross slip at Q = mu P, and wear driven by the local slip."""

import math

import h5py
import numpy as np
import pytest

from components.bodies.geometry import hertz_half_width
from cosim.run import run_scenario
from cosim.scenario import load_scenario, loads_scenario
from cosim.scene import build_scene

MU, FORCE, R, E, NU = 0.9, 18.5e3, 6e-3, 200e9, 0.3  # McColl's pair: steel on steel
E_STAR = E / (2 * (1 - NU ** 2))
A_HERTZ = hertz_half_width(FORCE, R, E_STAR)  # 35.9 um


def cylinder_on_flat(amplitude: float, t_end: float, wear: bool = False) -> list[str]:
    """Force-controlled steel cylinder (R = 6 mm) on a steel flat, Coulomb mu = 0.9, one
    triangular stroke of ``amplitude`` from t_slide = 1 s, isothermal; mesh a/16 at level 0."""
    keys = [f"materials.{b}.{k}={v}" for b in ("slider", "base") for k, v in (("E", E), ("nu", NU))]
    keys += ["geometry.slider_shape=cylinder", f"geometry.cylinder_radius={R}",
             "geometry.slider_height=6e-3", "geometry.base_length=20e-3", "geometry.base_height=10e-3",
             "mesh.level=0", "mesh.elements_per_half_width=16", "loading.normal.control=force",
             f"loading.normal.force={FORCE}", "loading.motion=triangular",
             f"loading.amplitude={amplitude}", "loading.frequency=1.0", "loading.t_press=0.5",
             "loading.t_slide=1.0", f"loading.t_end={t_end}", "coupling.dt=0.0025",
             "coupling.dt_max=0.0025", "friction.model=coulomb", f"friction.mu={MU}",
             "physics.thermal=false", "output.figures=false", "output.vtu=false",
             "output.snapshots=[]"]
    if not wear:
        return keys + ["physics.slider_wear=false", "physics.base_wear=false"]
    return keys + [f"wear.{b}.{k}" for b in ("slider", "base")
                   for k in ("fmu=archard", "parameters.k=1e-12")]


def stick_zone_half_width(p, tau, x):
    """c (m) from the stick nodes' margin mu p - |tau|, which Mindlin's solution makes
    proportional to sqrt(c^2 - x^2): the least-squares fit of margin^2 = K (c^2 - x^2)."""
    stick = (p > 0) & (np.abs(tau) < MU * p * (1 - 1e-9))
    if np.count_nonzero(stick) < 3:
        return 0.0
    margin2 = (MU * p[stick] - np.abs(tau[stick])) ** 2
    (k_c2, k), *_ = np.linalg.lstsq(np.column_stack([np.ones(stick.sum()), -x[stick] ** 2]),
                                    margin2, rcond=None)
    return math.sqrt(k_c2 / k)


@pytest.fixture(scope="module")
def mindlin(tmp_path_factory):
    out = tmp_path_factory.mktemp("mindlin")
    run_scenario(loads_scenario("", "mindlin", cylinder_on_flat(4e-6, 1.25)), out)
    with h5py.File(out / "results.h5") as f:
        return {k: f[v][:] for k, v in (("t", "windows/t"), ("p", "interface/slider/p"),
                                        ("tau", "interface/slider/tau"),
                                        ("x", "interface/slider/x"),
                                        ("Q", "global/tangential_force"),
                                        ("P", "global/normal_force"))}


def test_cattaneo_mindlin_stick_zone(mindlin):
    """Issue 12: partial slip of the cylinder: c/a = sqrt(1 - Q/(mu P)) within 3 % (measured
    at most 0.8 % for Q/(mu P) in [0.1, 0.8], a/16 elements); the shear follows Mindlin's
    q(x) = mu p0 [sqrt(1 - x^2/a^2) - (c/a) sqrt(1 - x^2/c^2)]: its rms error over the contact
    is below 2.5 % of mu p0 (measured 0.6-0.8 %; the largest, 4-6 %, is at the contact edge,
    where the Hertz pressure itself has an infinite slope)."""
    d = mindlin
    ratio = np.abs(d["Q"]) / (MU * d["P"])
    checked = np.flatnonzero((d["t"] > 1.0) & (ratio >= 0.1) & (ratio <= 0.8))
    assert checked.size >= 10
    p0 = 2 * FORCE / (math.pi * A_HERTZ)
    for i in checked:
        c = stick_zone_half_width(d["p"][i], d["tau"][i], d["x"])
        assert c / A_HERTZ == pytest.approx(math.sqrt(1 - ratio[i]), rel=0.03), ratio[i]
        x = d["x"]
        c_exact = A_HERTZ * math.sqrt(1 - ratio[i])
        q = MU * p0 * (np.sqrt(np.clip(1 - x ** 2 / A_HERTZ ** 2, 0, None))
                       - (c_exact / A_HERTZ) * np.sqrt(np.clip(1 - x ** 2 / c_exact ** 2, 0, None)))
        inside = np.abs(x) < A_HERTZ
        rms = np.sqrt(np.mean((np.abs(d["tau"][i]) - q)[inside] ** 2))
        assert rms < 0.025 * MU * p0


def test_gross_slip_beyond_mu_P(mindlin):
    """Past Q = mu P the whole contact slips and the tangential force is mu P (to 1e-9)."""
    d = mindlin
    last = -1
    loaded = d["p"][last] > 0
    assert np.allclose(np.abs(d["tau"][last][loaded]), MU * d["p"][last][loaded], rtol=1e-9)
    assert abs(d["Q"][last]) == pytest.approx(MU * FORCE, rel=1e-9)
    assert d["Q"][last] < 0  # the friction on the slider opposes its motion (+x)


def test_partial_slip_wears_only_where_it_slips(tmp_path):
    """Fretting in partial slip (amplitude 0.5 um, Q < mu P): the local slip, not the stroke,
    drives the wear: nothing wears in the central stick zone, the slip annulus wears, and the
    base loses what the slider's p v gives for the same coefficient: its worn area equals the
    slider's recession integrated with the slider's contact weights (to 1e-9; the slider's own
    ALE audit integrates over x and differs by the slope term (a/R)^2/2 = 1.8e-5 at the edge)."""
    summary = run_scenario(loads_scenario("", "partial", cylinder_on_flat(0.5e-6, 2.0, wear=True)),
                           tmp_path)
    with h5py.File(tmp_path / "results.h5") as f:
        x, h = f["interface/slider/x"][:], f["interface/slider/h"][-1]
        Q, P = f["global/tangential_force"][:], f["global/normal_force"][:]
        worn_b = f["global/worn_base"][-1]
    assert np.max(np.abs(Q) / (MU * P)) < 0.9  # never in gross slip
    centre = np.abs(x) < 0.3 * A_HERTZ
    assert np.all(h[centre] == 0.0) and h.max() > 0
    assert np.argmax(h) != np.argmin(np.abs(x))
    weights = build_scene(loads_scenario("", "partial", cylinder_on_flat(0.5e-6, 2.0))).contact_weights(
        "slider")
    assert worn_b == pytest.approx(weights @ h, rel=1e-9, abs=0)
    assert summary["mass_audit_rel_error"] < 1e-10


MCCOLL = "scenarios/validation/mccoll2004_fretting.toml"


def solve_steps(structural, steps, clear):
    """Step McColl's structural component (no wear) through ``steps`` (t, dt), each twice from
    the same start (as a window's second coupling iteration does); with ``clear``, its kept
    operators, factorisations and guesses dropped before every solve (the solver without
    them). Returns the outputs of the steps and the Newton iterations."""
    token, outputs, iterations = structural.save_state(), [], 0
    for t, dt in steps:
        structural.save_state(token)
        for _ in range(2):
            structural.restore_state(token)
            if clear:
                structural._coulomb_operators.clear()
            structural.do_step(t, dt)
            iterations += int(structural._state["newton_iterations"][0])
        outputs.append(structural.get_outputs())
    return outputs, iterations


def test_kept_operators_factors_and_guesses_do_not_change_the_solution():
    """Issue 19 (the McColl validation in <= 60 s): the interface operator kept per offset X,
    the LU factors kept per node-state set and the last states at X as the first guess only
    save work. Over the press, two strokes of McColl's pair, a moved base mesh (the kept
    operators must go with it) and two strokes more, each step solved twice from the same
    start, the tractions, gaps and slips equal those of the solver without them to 1e-12
    (measured: bit-identical), in 0.8x its Newton iterations or fewer (measured 0.66x; 0.27x
    over the whole validation run, whose cycles repeat). Planted faults, each caught: the
    factor key without the fresh-stick code (the fresh node's row tau_i = 0 reused for a
    sticking spring: tau off by its whole size), and move_mesh not clearing the kept operators
    (the old mesh's compliance: p off by 2.9e-5 of its peak)."""
    dt = 0.025
    press = [(k * dt, dt) for k in range(40)]  # ramp to 0.5 s, held to 1 s
    strokes = [(1.0 + k * dt, dt) for k in range(160)]  # four cycles at 1 Hz
    runs = []
    for clear in (False, True):
        structural = build_scene(load_scenario(MCCOLL)).structural
        structural.initialize(0.0)
        before, its_before = solve_steps(structural, press + strokes[:80], clear)
        coords = structural.base.mesh.p.copy()
        coords[1] *= 1.0 - 1e-3  # the base 0.1 % lower, as a worn mesh moves along y
        structural.move_mesh("base", coords)
        after, its_after = solve_steps(structural, strokes[80:], clear)
        runs.append((before + after, its_before + its_after))
    (kept, its_kept), (plain, its_plain) = runs
    for a, b in zip(kept, plain):
        for key in ("p", "tau", "v", "gap", "Y"):
            scale = max(np.max(np.abs(b[key])), 1e-300)
            assert np.max(np.abs(a[key] - b[key])) <= 1e-12 * scale, key
    assert its_kept <= 0.8 * its_plain, (its_kept, its_plain)


def test_kept_operators_stay_within_their_memory_budget(monkeypatch):
    """The interface operators kept per offset X (components/structural/fe.py) stay within
    OPERATOR_CACHE_BYTES, the least recently used dropped first, and a kept one is returned
    as it is. Budget set to 3.5 operators of McColl's pair (445,568 bytes each, measured):
    after six offsets, three kept, the last three; planted fault: no eviction (six kept),
    caught."""
    from components.structural import fe

    structural = build_scene(load_scenario(MCCOLL)).structural
    one = structural._build_coulomb_operator(0.0)[1].nbytes
    monkeypatch.setattr(fe, "OPERATOR_CACHE_BYTES", 3.5 * one)
    offsets = [k * 2.5e-6 for k in range(6)]
    for X in offsets:
        structural._coulomb_operator(X)
    kept = structural._coulomb_operators
    assert list(kept) == offsets[3:]
    assert sum(entry[1].nbytes for entry in kept.values()) <= fe.OPERATOR_CACHE_BYTES
    assert structural._coulomb_operator(offsets[-1]) is kept[offsets[-1]]
