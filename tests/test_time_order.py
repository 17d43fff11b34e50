"""Observed order in dt of the wear coupling (issue 19 item 2; docs/design.md section 4).

The small scene: the shipped ``archard_thermal`` wear FMU (Co-Simulation, 3 points) coupled by the
master (Gauss-Seidel, IQN-ILS) to :class:`PressedContact`, a quasi-static contact whose pressure
falls with the recession it receives (``p = p0(t) (1 - h / h_c)``: the wear-pressure feedback of
the real scene), sliding from rest at ``T_SLIDE`` (the speed jumps there, as at the paper's slide
start) and heating the surface across the law's softening range. Self-convergence over 4 dt
(``dt, dt/2, dt/4, dt/8``), the reversals and the slide start on window ends for every dt; the
observed orders are log2 of the ratios of successive differences of the final recession.
"""

import math
import zipfile

import numpy as np
import pytest

from components.contract import NativeComponent, Port
from components.bodies.kinematics import Kinematics
from components.wear.fmu import WearFmuComponent
from cosim.master import Master, Settings, Stage
from cosim.run import run_scenario
from cosim.scenario import load_scenario
from cosim.scene import build_scene
from cosim.studies.time_order import COARSE_3D, crossing_histories, folder_of, histories, orders
from tests.fmi2_point import VARIABLE_MAP, build_point_fmu

T_SLIDE, T_END = 1.0, 2.5  # s: the run ends on a reversal
# s: T_SLIDE and the reversals (T_SLIDE + 0.5 + k s) on window ends for each
DTS = (0.05, 0.025, 0.0125, 0.00625)
N = 3
LAW = {"k_wear": 0.05, "m_mu": 4.5, "Y_c": 146e6, "Y_m": 132e6, "T_c": 457.0, "dT0": 30.5,
       "n_hard": 0.05}  # the reference slider's archard_thermal parameters (SI)
KINEMATICS = Kinematics(t_press=0.5, t_slide=T_SLIDE, amplitude=5e-3, frequency=0.5)


class PressedContact(NativeComponent):
    """Quasi-static contact at n points (SI): input the recession ``h`` (m); outputs at the
    window's end ``p = p0 (1 + 0.3 sin t) (1 - h / h_c)`` (Pa), ``v = V(t)`` of
    :data:`KINEMATICS` (m/s, 0 before T_SLIDE), ``mu = 0.3 + 0.02 sin t`` (1) and
    ``T = T0 + dT (1 - exp(-t / tau))`` (K), with the points' p0 and dT spread by 10 %."""

    def __init__(self, n: int, h_c: float = 4e-6):
        self.name, self.n, self.h_c = "contact", n, h_c
        self.inputs = (Port("h", "contact", (n,), "m"),)
        self.outputs = tuple(Port(f, "contact", (n,), u)
                             for f, u in (("p", "Pa"), ("v", "m/s"), ("mu", "1"), ("T", "K")))
        self._in = {"h": np.zeros(n)}
        self.spread = np.linspace(0.9, 1.1, n)
        self.initialize(0.0)

    def initialize(self, t0: float) -> None:
        self.t = float(t0)
        self._state = {"t": np.array([self.t]), **self._fields(self.t, np.zeros(self.n))}

    def _fields(self, t: float, h: np.ndarray) -> dict[str, np.ndarray]:
        p = 50e6 * self.spread * (1.0 + 0.3 * math.sin(t)) * (1.0 - h / self.h_c)
        T = 293.15 + 180.0 * self.spread * (1.0 - math.exp(-t / 0.8))
        return {"p": p, "v": np.full(self.n, KINEMATICS.V(t)),
                "mu": np.full(self.n, 0.3 + 0.02 * math.sin(t)), "T": T}

    def do_step(self, t: float, dt: float) -> None:
        self._check_step(dt)
        self._state = {"t": np.array([t + dt]), **self._fields(t + dt, self._in["h"])}
        self.t = t + dt

    def get_outputs(self) -> dict[str, np.ndarray]:
        return {k: self._state[k].copy() for k in ("p", "v", "mu", "T")}

    def terminate(self) -> None:
        pass


def final_recession(dt: float, **wear_options) -> np.ndarray:
    """h (m) at T_END of the small scene run with windows of dt (s)."""
    contact = PressedContact(N)
    wear = WearFmuComponent("archard_thermal", N, name="wear", parameters=LAW,
                            interface="co-simulation", **wear_options)
    try:
        stages = [Stage(contact, ("h",), ("p", "v", "mu", "T"), lambda f: {"h": f["h"]}, dict),
                  Stage(wear, ("p", "v", "mu", "T"), ("h",),
                        lambda f: {k: f[k] for k in ("p", "v", "mu", "T")},
                        lambda o: {"h": o["h"]})]
        master = Master(stages, {"h": np.zeros(N), **contact.get_outputs()}, {"h": "h"},
                        Settings(dt=dt, dt_max=dt, rtol=1e-12, atol={"h": 1e-24}),
                        events=(T_SLIDE,))
        master.run(0.0, T_END)
        return wear.get_outputs()["h"]
    finally:
        wear.terminate()


def observed_orders(**wear_options) -> tuple[list[float], float]:
    """Successive observed orders over DTS, and the finest difference relative to h."""
    h = [final_recession(dt, **wear_options) for dt in DTS]
    diffs = [np.max(np.abs(a - b)) for a, b in zip(h, h[1:])]
    return ([math.log2(a / b) for a, b in zip(diffs, diffs[1:])],
            diffs[-1] / np.max(np.abs(h[-1])))


def test_linear_inputs_are_second_order(record_property):
    """'linear' (the trapezoid, held at the slide start): observed orders >= 1.8 over 4 dt.

    Measured 2.11 and 2.05, the finest difference 6.5e-5 of h (asserted below 2e-4); the
    planted faults 'linear' stepping with the end values and Kinematics.speed_jumps never true
    (no hold at the slide start) fail it."""
    orders, rel = observed_orders(wear_inputs="linear", restart=KINEMATICS.speed_jumps)
    record_property("orders_linear", orders)
    assert min(orders) >= 1.8, orders
    assert rel < 2e-4, rel


def test_held_inputs_are_first_order(record_property):
    """'held': observed orders within 0.3 of 1 (measured 1.10, 1.05; the finest difference
    2.4e-3 of h, 37x the linear one, asserted above 8e-4)."""
    orders, rel = observed_orders(wear_inputs="held")
    record_property("orders_held", orders)
    assert all(abs(o - 1.0) <= 0.3 for o in orders), orders
    assert rel > 8e-4, rel


def test_linear_without_the_slide_start_hold_drops_to_first_order():
    """Why the first window after the speed jump holds: interpolating from the speed at rest
    (v = 0) to the sliding speed costs an O(dt) error in that one window, so the order falls to
    1 (measured 1.13, 1.07; asserted within 0.45 of 1); with the hold it is 2 (test above)."""
    orders, _ = observed_orders(wear_inputs="linear")
    assert all(abs(o - 1.0) <= 0.45 for o in orders), orders


@pytest.mark.parametrize("form", ["linear", "held"])
def test_one_window_steps_with_the_mean_or_the_end_inputs(form):
    """After a first (held) step at inputs A, a step ending at inputs B advances h by exactly the
    mean of the steps of fresh components held at A and at B ('linear') or by the one at B
    ('held'), to 1e-12 relative: the two forms are the trapezoidal rule and the held end values."""
    a = {k: np.full(2, x) for k, x in (("p", 40e6), ("v", 0.01), ("mu", 0.3), ("T", 300.0))}
    b = {k: np.full(2, x) for k, x in (("p", 80e6), ("v", 0.03), ("mu", 0.25), ("T", 420.0))}
    dt = 0.01

    def step(inputs_by_window, wear_inputs):
        comp = WearFmuComponent("archard_thermal", 2, parameters=LAW, wear_inputs=wear_inputs)
        try:
            comp.initialize(0.0)
            h = [comp.get_outputs()["h"]]
            for k, inputs in enumerate(inputs_by_window):
                comp.set_inputs(inputs)
                comp.do_step(k * dt, dt)
                h.append(comp.get_outputs()["h"])
            return np.diff(h, axis=0)
        finally:
            comp.terminate()

    dh = step([a, b], form)[1]
    at_b = step([b], "held")[0]
    expected = (step([a], "held")[0] + at_b) / 2 if form == "linear" else at_b
    assert np.all(dh > 0)
    np.testing.assert_allclose(dh, expected, rtol=1e-12)


def test_speed_jumps_at_the_slide_start_and_the_triangular_reversals_only():
    """Kinematics.speed_jumps: true at t_slide and at the triangular reversals (within half a
    tick), false between them and at the sinusoidal reversals, where the speed is continuous."""
    sine = KINEMATICS
    tri = Kinematics(t_press=0.5, t_slide=T_SLIDE, amplitude=5e-6, frequency=2.0,
                     motion="triangular")
    assert sine.speed_jumps(T_SLIDE) and sine.speed_jumps(T_SLIDE + 4e-7)
    assert not any(sine.speed_jumps(t) for t in (0.5, T_SLIDE - 2e-6, T_SLIDE + 0.5, 2.0))
    reversals = tri.events(3.0)  # every 0.25 s from 1.125 s
    assert reversals and all(tri.speed_jumps(t) for t in [T_SLIDE, *reversals])
    assert not any(tri.speed_jumps(t) for t in (T_SLIDE + 0.25, T_SLIDE + 0.0625,
                                                reversals[0] + 2e-6))


@pytest.mark.parametrize("overrides, form", [
    ([], "linear"),
    (['coupling.wear_inputs="held"'], "held"),
    (['coupling.scheme="explicit"'], "held"),  # lagged values
    (['friction.model="coulomb"'], "held"),  # the slip speed is a window's mean
])
def test_scene_wear_fmus_take_the_form_of_the_scenario(overrides, form):
    """coupling.wear_inputs reaches every wear FMU of the reference scene (default 'linear',
    issue 19: the planted default 'held' is caught here); explicit coupling and Coulomb friction
    hold."""
    scene = build_scene(load_scenario("scenarios/reference.toml", ["mesh.level=0", *overrides]))
    try:
        assert {name: c.input_form for name, c in scene.wear.items()} == \
            {"wear_slider": form, "wear_base": form}
        assert not any("discrete" in w for w in scene.warnings)
    finally:
        scene.terminate()


def test_fmu_with_a_discrete_input_falls_back_to_held_and_warns(tmp_path):
    """An FMI 2.0 FMU whose pressure input is declared discrete runs 'held' under 'linear',
    with a warning naming the FMU, the variable and the fallback; its steps then equal those of
    the same FMU run 'held' (exactly)."""
    continuous = build_point_fmu(tmp_path)
    discrete = tmp_path / "point_archard_discrete.fmu"
    declared = '<ScalarVariable name="contact_pressure" valueReference="0" causality="input"'
    with zipfile.ZipFile(continuous) as src, zipfile.ZipFile(discrete, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                xml = data.decode()
                assert xml.count(declared) == 1
                data = xml.replace(declared, declared + ' variability="discrete"').encode()
            dst.writestr(item, data)

    def steps(path, form):
        comp = WearFmuComponent(path, 1, variable_map=VARIABLE_MAP, wear_inputs=form)
        try:
            comp.initialize(0.0)
            for k, p in enumerate((40e6, 80e6)):
                comp.set_inputs({"p": [p], "v": [0.02], "mu": [0.3], "T": [300.0]})
                comp.do_step(k * 0.01, 0.01)
            return comp.input_form, comp.warnings, comp.get_outputs()["h"]
        finally:
            comp.terminate()

    form, warnings, h = steps(discrete, "linear")
    assert form == "held" and len(warnings) == 1
    assert all(s in warnings[0] for s in ("point_archard_discrete.fmu", "contact_pressure",
                                          "discrete", "held"))
    assert np.array_equal(h, steps(continuous, "held")[2])
    assert steps(continuous, "linear")[:2] == ("linear", ())


def test_held_reproduces_the_numbers_before_the_key(tmp_path):
    """coupling.wear_inputs = 'held' is the form before issue 19: reference.toml at level 0,
    dt = 0.02 s, t_end = 3 s gives the summary of commit 535be2f but for the thermal BDF2
    restart at the slide start (components/thermal/fe.py), which removed its O(dt) error there:
    measured +0.469 % slider, +0.430 % base midpoint wear, +0.048 % and +0.013 % peak
    temperature against 535be2f; the values after it are asserted to 1e-9 relative (another
    BLAS; 'linear' differs by 8e-3). With the interface map of that time,
    contact.interface_map = 'linear' (the scene's 'auto' now averages: 2.7e-4 off)."""
    before = {"midpoint_wear_slider_m": 1.511315470608327e-07,
              "midpoint_wear_base_m": 1.6213739730238345e-08,
              "max_temperature_slider_K": 305.13416919331416,
              "max_temperature_base_K": 297.30520502763255}
    scenario = load_scenario("scenarios/reference.toml", [
        "coupling.dt=0.02", "mesh.level=0", "loading.t_end=3.0", "output.vtu=false",
        "output.figures=false", "output.snapshots=[]", 'coupling.wear_inputs="held"',
        "contact.interface_map=linear"])
    summary = run_scenario(scenario, tmp_path / "run")
    assert summary["wear_inputs"] == {"wear_slider": "held", "wear_base": "held"}
    for key, value in before.items():
        assert summary[key] == pytest.approx(value, rel=1e-9, abs=0), key


def reference_histories(form: str | None, tmp_path, path: str = "scenarios/reference.toml",
                        overrides=("mesh.level=0", "loading.t_end=3.0")) -> list[dict]:
    """The scenario ``path`` (default: the reference scene at level 0, t_end = 3 s) at
    :data:`cosim.studies.time_order.DTS` with ``coupling.wear_inputs = form`` (None: the
    default): :func:`cosim.studies.time_order.histories`."""
    chosen = [] if form is None else [f'coupling.wear_inputs="{form}"']
    return histories(path, [*overrides, *chosen], tmp_path / str(form))


def self_convergence_orders(runs: list[dict]) -> dict[str, float]:
    """The observed orders of the midpoint wear, the contact temperature histories and the peak
    temperatures (of the BDF2 interpolant: cosim.studies.time_order.interpolant_peak)."""
    found = orders(runs)
    return {k: found[k] for k in ("h_slider", "h_base", "T_slider", "T_base", "peak_T_slider",
                                  "peak_T_base")}


def test_reference_scene_is_second_order_by_default(tmp_path, record_property):
    """Reference scene with the default keys ('linear' wear inputs, the thermal BDF2 restarted at
    the slide start): observed order over the 4 dt (log2 of the first over the last successive
    difference, / 2) of the final midpoint wear, of the contact temperature histories (max over
    nodes and the common window ends of the differences) and of the peak temperatures (the BDF2
    interpolant's) >= 1.9. Measured (2026-12-25, the scene's 'auto' interface map, averaged for
    its flat slider): wear slider 2.01, base 2.08; temperature slider 2.42, base 2.23; peak
    slider 1.96, base 2.04 (with contact.interface_map = 'linear': 2.01, 2.03, 2.43, 2.22, 1.92,
    2.03: the level-0 scene's kinks at the node crossings cost less here than on the coarse 3D
    scene below). The sampled peak (summary max_temperature_*, the largest
    value at a window end) scatters more (slider 1.68, base 2.44: each dt samples the peak at
    other instants). Planted faults: the thermal restart never true -> orders 0.92-1.08
    (measured); the default back to 'held' -> wear orders near 1; the peak taken as the sampled
    one (interpolant_peak returning the largest sample) -> 1.68; all caught."""
    runs = reference_histories(None, tmp_path)
    assert all(r["wear_inputs"] == {"wear_slider": "linear", "wear_base": "linear"} for r in runs)
    orders = self_convergence_orders(runs)
    record_property("orders_reference_default", orders)
    assert min(orders.values()) >= 1.9, orders


@pytest.mark.parametrize("form", ["linear", "held"])
def test_coarse_3d_scene_is_second_order_with_linear_inputs(form, tmp_path, record_property):
    """A coarse 3D reference scene (15,720 structural DOFs), the same 4 dt as the 2D test, with
    its default interface map ('auto': averaged for the flat slider): 'linear' wear inputs are
    second order in the midpoint wear, the contact temperatures and the peak temperatures
    (asserted >= 1.9; measured: wear slider 2.11, base 2.17; temperature slider 2.39, base 2.15;
    peak slider 2.02, base 2.08). Planted: contact.interface_map = 'linear' brings the
    slider's peak to 1.89 (caught; the rest 2.14-2.41): the peak lies at the slider's
    leading-edge node (x = 5 mm, z = 0) at t = 1.82 s, 25 ms after the slider's nodes cross the
    base's at X = 4 mm, where the linear map's weights have a kink in X (the halving ladder
    through the crossings, the slow test below, brings it back to 2.01). 'held' stays first
    order in the wear (measured 1.03 / 1.02, asserted < 1.4: the planted fault the test guards
    against; its temperatures are second order as with 'linear'). About 10 s.
    It ends at 1.9 s, before the slider's trailing edge reaches the base midpoint: at 2.0 s
    (X = A = L/2) the edge's pressure peak arrives on that node in the last window, and the base
    midpoint's wear difference between the two finest runs is erratic (measured orders 0.96 then
    5.82 at 2.7e-13 and 2.5e-15 m, i.e. below 1e-4 of its 4.1e-9 m); the slider's stays 2.07."""
    orders = self_convergence_orders(reference_histories(form, tmp_path, "scenarios/reference_3d.toml",
                                                 COARSE_3D))
    record_property(f"orders_coarse_3d_{form}", orders)
    if form == "linear":
        assert min(orders.values()) >= 1.9, orders
    else:
        assert min(orders["h_slider"], orders["h_base"]) < 1.4, orders


@pytest.mark.slow
def test_coarse_3d_peak_is_second_order_through_the_node_crossings(tmp_path, record_property):
    """The coarse 3D scene with the linear interface map on the halving ladder with a window end
    on every node crossing (:func:`cosim.studies.time_order.crossing_histories`, 100-800
    windows): the slider's peak temperature, 1.89 on equal windows with that map (the test
    above's planted fault), is second order, and so are the wear and
    the base's peak (asserted >= 1.9; measured: peak T slider 2.01, base 2.11, wear slider 2.10,
    base 2.35; the slider peak's differences over Δt² 6.43, 6.31, 6.13 K/s² at 1.826 s): the
    kinks at the crossings account for the shortfall. Planted fault: the master's equal windows
    of at most Δt up to each crossing (the window ends before the halving ladder, step ratios
    1.67-1.92 between rungs): peak T slider 1.81, wear slider 1.80 (measured; caught)."""
    linear = [*COARSE_3D, "contact.interface_map=linear"]
    histories("scenarios/reference_3d.toml", linear, tmp_path / "equal", (0.01,))
    runs = crossing_histories("scenarios/reference_3d.toml", linear,
                              folder_of(tmp_path / "equal", 0.01), tmp_path / "crossings")
    orders = self_convergence_orders(runs)
    record_property("orders_coarse_3d_crossings", orders)
    assert min(orders[k] for k in ("h_slider", "h_base", "peak_T_slider", "peak_T_base")) >= 1.9, orders
