"""Heat that travels with a rotating body (issue 18 item 4): the advection of its material
through its mesh in the contact's frame (components/thermal/advection.py), verified against
Jaeger's moving band source, in the heat audit, and on the block-on-ring scene with heat.

Measured values and planted faults are in each test's docstring.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar
from scipy.special import k0e
from skfem import MeshHex1, MeshQuad1

from components.bodies.geometry import graded, refine, union, uniform
from components.bodies.materials import Material
from components.discretisation.fe import scalar_element
from components.thermal.advection import MaterialFlow, streamline_factor
from components.thermal.fe import HeatBody
from tests.test_heat_bc import account_residual, step_accounts, thermal_component

#: a steel-like half-space (k W/(m K), rho kg/m^3, c J/(kg K)); kappa = 1.28e-5 m^2/s
STEEL = Material("steel", E=200e9, nu=0.3, alpha=12e-6, k=50.0, rho=7800.0, c=500.0)
HALF, FLUX, T0 = 1e-3, 1e6, 293.15  # m (band half-width l), W/m^2, K


def band_rise(X: float, peclet: float) -> float:
    """Jaeger's quasi-steady surface temperature rise of a half-space sliding at speed v in +x
    under a band source |x| <= l of flux q (J. C. Jaeger, Proc. R. Soc. N.S.W. 76 (1942) 203;
    X. Tian & F. E. Kennedy, J. Tribol. 116 (1994) 167), in units of q l / (pi k), at X = x / l,
    Pe = v l / (2 kappa): ``integral over |X'| <= 1 of exp(Pe (X - X')) K0(Pe |X - X'|) dX'``
    (the line source's ``exp(v xi / 2 kappa) K0(v r / 2 kappa)``, doubled by the insulated
    surface), by quadrature with the scaled ``k0e`` (``exp(a) K0(a)``), the logarithmic
    singularity at X' = X and the end of the upstream tail, 30 / Pe beyond, as end points."""
    def kernel(s):  # s = X - X'
        a = peclet * abs(s)
        return k0e(a) if s >= 0 else k0e(a) * math.exp(-2.0 * a)

    inside = [p for p in (X, X + 30.0 / peclet) if -1.0 < p < 1.0]  # the upstream decays by 1/Pe
    ends = [-1.0, *inside, 1.0]
    return sum(quad(lambda xp: kernel(X - xp), a, b, limit=200, epsabs=0, epsrel=1e-10)[0]
               for a, b in zip(ends[:-1], ends[1:]))


def band_peak_and_mean(peclet: float) -> tuple[float, float]:
    """Jaeger's peak and band-mean surface rise (units q l / (pi k); :func:`band_rise`)."""
    best = minimize_scalar(lambda X: -band_rise(X, peclet), bounds=(-1.0, 1.0), method="bounded",
                           options={"xatol": 1e-9})
    mean = 0.5 * quad(lambda X: band_rise(X, peclet), -1.0, 1.0, limit=200, epsrel=1e-10)[0]
    return max(-best.fun, band_rise(1.0, peclet)), mean


def band_mesh(peclet: float, level: int, dim: int = 2):
    """The half-space y <= 0 as a rectangle graded to the band |x| <= l: 10 elements per l over
    the band (level 0), sizes growing by 1.2 to ``l + 8 l / Pe`` upstream and downstream (the
    field's upstream decay length is l / (2 Pe)) and a first height ``l / (20 sqrt(2 Pe))`` (a
    twentieth of the thermal layer) growing by 1.2 to ``12 l / sqrt(Pe)`` below (about 8 of the
    wake's depth at the outflow); ``level`` halves every element. In 3D extruded one element
    along z."""
    l = HALF
    reach = l + 8.0 * l / peclet
    side = l + graded(reach - l, l / 10, 1.2)
    x = refine(union(uniform(-l, l, l / 10), side, -side), level)
    y = -refine(graded(12.0 * l / math.sqrt(peclet), l / (20.0 * math.sqrt(2.0 * peclet)), 1.2),
                level)[::-1]
    top = {"contact": lambda p: np.abs(p[1]) < 1e-12}
    if dim == 2:
        return MeshQuad1.init_tensor(x, y).with_boundaries(top)
    return MeshHex1.init_tensor(x, y, np.array([0.0, l / 10])).with_boundaries(top)


def steady_band(peclet: float, level: int, dim: int = 2) -> tuple[float, float]:
    """The thermal kind's quasi-steady peak and band-mean surface rise under the band (units q l
    / (pi k)): one implicit-Euler step of 1e9 diffusion times (the steady solve to 1e-9), the
    material entering upstream at T0 (inflow ``held``), the flux ``integral of q phi_i`` over
    the band's facets. The mean integrates the linear surface field exactly."""
    from skfem import FacetBasis, LinearForm

    mesh = band_mesh(peclet, level, dim)
    speed = 2.0 * STEEL.diffusivity * peclet / HALF
    body = HeatBody(mesh, [STEEL] * mesh.t.shape[1],
                    flow=MaterialFlow(speed=speed, track=1.0, inflow="held", T_inflow=T0))
    facets = FacetBasis(mesh, scalar_element(mesh), facets=mesh.boundaries["contact"])
    share = LinearForm(lambda v, w: (np.abs(w.x[0]) <= HALF) * v).assemble(facets)[body.nodes]
    T, _ = body.step(np.full(mesh.p.shape[1], T0), None, 1e9 * HALF ** 2 / STEEL.diffusivity, 1.0,
                     FLUX * share)
    rise = (T[body.nodes] - T0) * math.pi * STEEL.k / (FLUX * HALF)
    return float(rise.max()), float(share @ rise / share.sum())


def test_jaeger_reference_reaches_its_high_peclet_limit():
    """The quadrature of Jaeger's integral against its high-Pe limit (a 1D half-space heated
    for (x + l) / v): peak ``2 sqrt(pi / Pe)`` at the trailing edge and mean two thirds of it (units
    q l / (pi k)); at Pe = 1e4 measured 6.1e-5 and 1.9e-5 (the limit's own O(1/sqrt(Pe))
    correction), asserted 2e-4."""
    peak, mean = band_peak_and_mean(1e4)
    limit = 2.0 * math.sqrt(math.pi / 1e4)
    assert peak == pytest.approx(limit, rel=2e-4) and mean == pytest.approx(2 / 3 * limit, rel=2e-4)


#: Pe -> measured relative errors of (peak, mean) at mesh levels 0 and 1
BAND_ERRORS = {1: ((1.31e-3, 1.99e-3), (3.38e-4, 5.31e-4)),
               10: ((7.71e-3, 1.21e-3), (1.43e-3, 2.68e-4)),
               100: ((7.12e-3, 1.10e-2), (4.65e-4, 5.65e-3))}


@pytest.mark.parametrize("peclet", sorted(BAND_ERRORS))
def test_moving_band_source_matches_jaeger_and_converges(peclet):
    """Issue 18: the thermal kind with the advection term on a rectangle graded to the band
    (:func:`band_mesh`; half-space sliding under a fixed band source, quasi-steady) against
    Jaeger's peak and band-mean surface temperature, within 2 % at Pe = 1, 10, 100. Measured
    (level 0 / level 1, every element halved): Pe 1: peak -0.13 % / -0.034 %, mean -0.20 % /
    -0.053 %; Pe 10: +0.77 % / +0.14 %, +0.12 % / +0.027 %; Pe 100: -0.71 % / +0.047 %, +1.10 %
    / +0.57 % (the SUPG's O(h) at an element Peclet number of 10 along x). Asserted: each level-1
    error below 3x its measured value (all within the issue's 2 %) and below 0.6x the level-0 one.
    Planted once: the advection matrix dropped (diffusion only, the inflow term kept) made the
    level-1 peak 3.1x, 5.2x and 19x Jaeger's at Pe 1, 10, 100: caught at every Pe. Without the
    stabilisation the level-1 errors stay below 0.5 % (the layer is crosswind-resolved), so the
    stabilisation is guarded by
    :func:`test_streamline_stabilisation_keeps_an_outflow_layer_exact`."""
    exact = band_peak_and_mean(peclet)
    errors = [[abs(fe / ref - 1.0) for fe, ref in zip(steady_band(peclet, level), exact)]
              for level in (0, 1)]
    for kind, (coarse, fine, measured) in enumerate(zip(errors[0], errors[1],
                                                        BAND_ERRORS[peclet][1])):
        assert fine < min(3.0 * measured, 0.02), (peclet, kind, errors)
        assert fine < 0.6 * coarse, (peclet, kind, errors)


def test_the_3d_kind_advects_as_the_2d_one():
    """One code path through the space: the band at Pe = 10 on hexahedra (the 2D mesh extruded by
    one element along z, the side faces insulated) gives the 2D peak and mean to 4e-13
    (measured), asserted 1e-11."""
    plane, solid = steady_band(10, 0), steady_band(10, 0, dim=3)
    assert solid == pytest.approx(plane, rel=1e-11, abs=0)


def outflow_layer(peclet: float, elements: int) -> float:
    """The steady channel ``rho c v T' = k T''`` on [0, L] (one element deep): material entering
    at T0 + 10 K (the weak inflow condition, Danckwerts's ``rho c v (T - T_in) = k T'``), the
    outflow face held at T0, so ``T = T_in + (T0 - T_in) exp(Pe (x/L - 1))``, Pe = v L / kappa.
    Returns the largest nodal error over the 10 K."""
    from components.thermal.heat_boundary import HeatBoundary

    L, rise = 10e-3, 10.0
    mesh = MeshQuad1.init_tensor(np.linspace(0.0, L, elements + 1), np.array([-L / elements, 0.0])
                                 ).with_boundaries({"contact": lambda p: np.abs(p[1]) < 1e-12,
                                                    "right": lambda p: np.abs(p[0] - L) < 1e-12})
    flow = MaterialFlow(speed=STEEL.diffusivity * peclet / L, track=1.0, inflow="held",
                        T_inflow=T0 + rise)
    body = HeatBody(mesh, [STEEL] * mesh.t.shape[1], conditions=HeatBoundary({}, {"right": T0}),
                    flow=flow)
    T, _ = body.step(np.full(mesh.p.shape[1], T0), None, 1e9 * L ** 2 / STEEL.diffusivity, 1.0,
                     np.zeros(body.nodes.size))
    exact = T0 + rise - rise * np.exp(peclet * (mesh.p[0] / L - 1.0))
    return float(np.max(np.abs(T - exact))) / rise


@pytest.mark.parametrize("peclet", [100.0, 1000.0])
def test_streamline_stabilisation_keeps_an_outflow_layer_exact(peclet):
    """The SUPG parameter (``tau = h/(2|w|) (coth Pe_h - 1/Pe_h)``) makes the 1D outflow layer
    nodally exact at element Peclet numbers 2.5 and 25 (20 elements): measured 9.5e-12 and
    9.1e-13 of the drop (the steady step's 1e-9 of transient and round-off), asserted 3e-11.
    Planted once: the stabilisation dropped (plain Galerkin) left node-to-node wiggles of 44 %
    and 92 % of the drop; both caught."""
    assert outflow_layer(peclet, 20) < 3e-11


def test_streamline_factor_is_continuous_at_its_series():
    """``coth Pe - 1/Pe`` and its series ``Pe/3 - Pe^3/45`` meet at Pe = 1e-3 (measured 2.4e-11
    apart, relative: the closed form's cancellation, eps / (Pe^2/3) at most 7e-10; asserted
    1e-10) and it is ``1 - 1/Pe`` at high Pe (measured exact; asserted 1e-12)."""
    below, above = streamline_factor(np.array([1e-3 * (1 - 1e-12), 1e-3 * (1 + 1e-12)]))
    assert above == pytest.approx(below, rel=1e-10)
    assert streamline_factor(np.array([1e3]))[0] == pytest.approx(1.0 - 1e-3, rel=1e-12)


RING = "scenarios/tribometer/block_on_ring_heat.toml"
SHORT_RING = ["mesh.level=0", "loading.t_end=3.0", "output.figures=false", "output.vtu=false",
              "output.snapshots=[]"]
ROUND_OFF = 6e-11  # of the generated heat (3x the largest measured below)


def test_ring_step_account_closes_with_advection_and_the_returned_inflow():
    """The thermal component of block_on_ring_heat.toml (level 0; its ring's material rotating
    through the segment, the returned inflow cooled by the track's h, the block held below, and
    here the segment's top convecting too) under a steady frictional flux: every BDF2 step, a
    retried one included, balances ``dt Q + in = stored + lost + out`` to 1.3e-11 of its
    frictional heat (measured; asserted 6e-11) while the heat advected out grows from 0.42 to
    1.8 of it as the ring warms (asserted > 0.14). The inflow node at the upstream end of the
    ring's surface (x = -L/2) returns after ``(2 pi - 2 asin(L / 2R)) R / v`` (to 1e-12) cooled
    by ``exp(-h t / (rho c d))``. Planted once: the inflow's ``B T_in`` left out of the step's
    load made the residuals 1.0 to 172 (caught); leaving the advected-out heat out
    of the account would make them the shares above, 0.42 or more."""
    th = thermal_component(RING, ["mesh.level=0", "thermal.slider.convection.top=1e3"])
    ring = th.slider.advection
    n = th.slider_x.size
    th.set_inputs({"p": np.full(n, 100e6) * (np.abs(th.slider_x) < 0.3e-3), "mu": np.full(n, 0.3),
                   "v": np.full(n, 0.2), "X": np.zeros(1)})
    accounts = step_accounts(th, 0.05, 5)
    residuals = [account_residual(generated, b) for generated, b in accounts]
    shares = [b["advected_out"] / generated for generated, b in accounts]
    assert max(residuals) < ROUND_OFF, residuals
    assert min(shares) > 0.14, shares  # the flow carries a real share
    p = th.slider.mesh.p
    corner = int(np.argmin(np.abs(p[0] + 5e-3) + np.abs(p[1] - p[1, th.slider.nodes].max())))
    R, v = 20e-3, 0.2
    transit = (2 * math.pi - 2 * math.asin(5e-3 / math.hypot(5e-3, R - p[1, corner]))) * R / v
    assert ring.flow.transit(p[:, [corner]])[0] == pytest.approx(transit, rel=1e-12)
    al = th.slider.materials[0]
    assert ring.decay[corner] == pytest.approx(
        math.exp(-50.0 * transit / (al.rho * al.c * np.ptp(p[1]))), rel=1e-12)


@pytest.fixture(scope="module")
def ring_runs(tmp_path_factory):
    """block_on_ring_heat.toml at level 0 for 2 s of sliding, with and without the advection:
    (summary, sorted x, last contact T) for each."""
    import h5py

    from cosim.run import run_scenario
    from cosim.scenario import load_scenario

    runs = {}
    for enabled in (True, False):
        out = tmp_path_factory.mktemp(f"ring_{enabled}")
        off = [] if enabled else ["thermal.advection.enabled=false",
                                  "thermal.advection.track_convection=0.0"]
        sc = load_scenario(RING, [*SHORT_RING, *off])
        summary = run_scenario(sc, out)
        with h5py.File(out / "results.h5") as f:
            x, T = f["interface/slider/x"][:], f["interface/slider/T"][-1]
            advected = float(np.sum(f["global/heat_step_advected_out"][:]))
        order = np.argsort(x)
        runs[enabled] = summary, x[order], T[order], advected
    return runs


def test_block_on_ring_with_heat_cools_along_the_track_and_its_audit_holds(ring_runs):
    """Issue 18: block_on_ring_heat.toml runs with heat (level 0, 2 s of sliding at 0.2 m/s) and
    its heat audit closes to 1.7e-11 (measured; asserted 6e-11) with the advected heat in it;
    the ring's surface is hottest just downstream of the contact's centre (measured x = +0.12 mm,
    the half-width 0.28 mm) and falls all along the track after it to the segment's end (7.9 K
    below the peak at x = +5 mm; asserted > 2.6 K and falling node by node). Heated in place
    (``thermal.advection.enabled = false``) the ring's contact is 23.6 K hotter (asserted > 7.9
    K) and its peak sits at the centre. Planted once: the flow's direction reversed put the peak
    upstream (x = -0.12 mm) and was caught."""
    summary, x, T, advected = ring_runs[True]
    assert summary["status"] == "ok" and advected > 0
    assert summary["heat_audit_rel_error"] < ROUND_OFF, summary["heat_audit_rel_error"]
    peak = int(np.argmax(T))
    assert 0 < x[peak] < 0.28e-3, x[peak]
    assert np.all(np.diff(T[peak:]) < 0) and T[peak] - T[-1] > 2.6, T[peak:]
    still = ring_runs[False]
    assert still[0]["heat_audit_rel_error"] < ROUND_OFF and still[3] == 0.0
    assert still[2].max() - T.max() > 7.9, (still[2].max(), T.max())


@pytest.mark.parametrize("overrides, words", [
    (["loading.track_length=0.1"], "is 2 pi x 0.0159155 m but geometry.cylinder_radius = 0.02 m"),
    (["physics.thermal=false"], "thermal.advection.track_convection = 50.0 set, but no material "
                                "flows"),
    (["thermal.advection.enabled=false", "thermal.advection.inflow=\"held\""],
     "thermal.advection.inflow = \"held\", thermal.advection.track_convection = 50.0 set"),
])
def test_advection_keys_that_cannot_apply_are_refused_naming_file_key_and_value(overrides, words):
    """A ring whose track is not 2 pi R, and inflow keys where no material flows, are refused
    before the run, naming the scenario file, the keys and their values."""
    from cosim.scenario import ScenarioError, load_scenario

    with pytest.raises(ScenarioError) as err:
        load_scenario(RING, overrides)
    assert "block_on_ring_heat.toml" in str(err.value) and words in str(err.value), str(err.value)


def test_a_returned_inflow_needs_a_mesh_symmetric_about_x0():
    """The returned inflow takes the outflow at the mirror node; a mesh without mirror nodes is
    refused with the node named."""
    mesh = MeshQuad1.init_tensor(np.array([-1e-3, 0.0, 2e-3]), np.array([-1e-3, 0.0])
                                 ).with_boundaries({"contact": lambda p: np.abs(p[1]) < 1e-12})
    with pytest.raises(ValueError, match=r"about x = 0: the node at \[-0.001, -0.001\] m"):
        HeatBody(mesh, [STEEL] * mesh.t.shape[1], flow=MaterialFlow(speed=1.0, track=1.0))


def test_a_rotating_base_carries_its_heat_downstream_and_its_audit_holds(tmp_path):
    """Pin-on-disc in 2D: the reference pair sliding continuously at 0.1 m/s on a rotating base
    (a 0.3 m track, level 0, 1.5 s of sliding), the base's material translating at -v under the
    slider: the heat audit closes to 8.4e-14 (measured; asserted 3e-13) with 1.2 kJ/m advected
    out per window, and the base's surface is hottest downstream of the slider's centre (x =
    -3 mm, asserted < 0; the returned heat comes in at 362 K at x = +20 mm). Planted once: the
    disc's speed sign reversed put the peak at x > 0 (caught)."""
    import h5py

    from cosim.run import run_scenario
    from cosim.scenario import load_scenario

    sc = load_scenario("scenarios/reference.toml", [
        "mesh.level=0", "loading.motion=continuous", "loading.slip_speed=0.1",
        "loading.track_length=0.3", "loading.t_end=3.0", *SHORT_RING[2:]])
    summary = run_scenario(sc, tmp_path)
    with h5py.File(tmp_path / "results.h5") as f:
        x, T = f["interface/base/x"][:], f["interface/base/T"][-1]
        out = f["global/heat_step_advected_out"][-1]
    assert summary["status"] == "ok" and out > 0
    assert summary["heat_audit_rel_error"] < 3e-13, summary["heat_audit_rel_error"]
    assert x[np.argmax(T)] < 0, x[np.argmax(T)]
