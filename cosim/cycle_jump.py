"""Long-term wear by cycle jumping (issue 12, docs/design.md section 3b).

Simulate a cycle, extrapolate the wear of the next ``dN - 1`` cycles from its per-cycle wear
increment, simulate the cycle that completes the block of ``dN``, and repeat. The wear
components keep integrating the simulated cycles only; the extrapolated recession is an
offset the scene adds to their output ``h`` (``Scene.offsets``), which leaves every FMU as it
is and is exact for laws whose rate does not depend on h (every shipped law). Heat and the
temperature are not extrapolated: a jump holds the thermal field, as if it repeated from cycle
to cycle. With ``physics.thermal = true`` the run warns so (in its warnings and in
``summary.json`` ``cycle_jump.warning``), with the change of the peak contact temperature over
the last simulated cycle (its end against its start, the same phase of the stroke) as the
measure of how far from thermal steady state the run is: a change above
:data:`THERMAL_DRIFT_LIMIT` of the temperature's rise above T0 is called far from it (the
temperatures, and the wear of temperature-dependent laws, are then those of the early cycles).

Error control: after the simulated cycle that completes a block, the change of the per-cycle
wear increment ``dh`` and of the contact pressure ``p`` (the slider's, averaged over the cycle)
against the cycle before the jump,
``e = max(|dh_k - dh_{k-1}|_1 / |dh_k|_1, |p_k - p_{k-1}|_1 / |p_k|_1)`` (norms weighted by the
contact weights, dh per wear region), estimates the relative error of the jump's extrapolated
wear (twice it, for a linearly changing increment). The cycle mean keeps the estimate from
seeing each contact-edge node that the wear brings into contact at some instant of the cycle
(the pressure at one instant jumps by that node's share, about 1 % on McColl's case). This
``cycle_jump.scheme = "increment"`` is the one of reciprocating strokes (``"auto"``).

Continuous sliding (``"auto"``: ``"conformal"``; measured on
``scenarios/tribometer/block_on_ring_long.toml``, docs/tribometers.md): the contact stays in
place and heals its own unevenness (a node worn too deep leaves the contact, its neighbours
wear until level), within a revolution at the node scale. Extrapolating the last cycle's
``dh`` is then unstable past a few cycles: the healing the simulated cycle did is extrapolated
too, and the increment see-saws from block to block (blocks of 2 to 8 revolutions at most;
with a looser check the scar turned to a saw-tooth 40 % of its depth). So the stationary body's
wear (the base of block-on-ring, the slider of pin-on-disc) is extrapolated *conformally*:
its counterface, whose shape its own wear leaves unchanged (a uniform recession), approaches
rigidly, and the body wears down to it, ``max(0, A - gap)`` (:func:`conformal_wear`; gap: the
structural normal gap, interpolated at the base's nodes), with the approach ``A`` that wears
the area ``(dN - 1)`` cycles of ``dh`` wear. ``dh`` is the rate of the simulated cycle's last
window, per cycle (that window has neither the nodes the jump brought into contact, which
slide only from the next window on, nor the unevenness the first window heals); the rotating
body's uniform recession is extrapolated as it is, except a rotating base under the conformally
worn pin (a disc, pin-on-disc): each of its lines z recedes by the pin's conformal wear on that
line over its track (:meth:`CycleJumps._disc_wear`), so the disc wears from the same contact as
the pin over the jump, not from the last window's pressure (which the conformal wear changes:
extrapolated from it, the disc's track came out 43 % too deep at 100 revolutions of
pin_on_disc_3d.toml). The relative change of ``dh`` steps by 3 to
7 % whenever the widening scar takes in a contact-edge node, whatever ``dN``, so it is no
measure of a jump's error here: ``e`` is the extrapolated wear's error in wear units, if
``dh`` changes linearly over the block ``(dN - 1) |dh_k - dh_(k-1)| / 2``, over the total wear
``|h|`` (weighted by the contact weights, the largest over the wear fields; it bounds the
true error, measured 0.17 to 0.65 of it), and the change of ``dh`` itself is held to
``cycle_jump.stability_tolerance`` (0.25): ``e = max(wear error, nonconformity, c tolerance /
stability_tolerance)``, ``c`` the relative change of ``dh``. The conformal recession assumes a
contact that wears uniformly (each contact node by the approach); one that does not yet (the
Hertzian start of a ball-ended pin, whose pressure falls from 800 to 70 MPa over 300
revolutions while its centre wears twice as fast as its rim) keeps its unevenness over a jump,
which the next simulated cycle heals only in part (its healing takes tens of revolutions there):
the ``nonconformity`` (:meth:`CycleJumps.nonconformity`) is the block's conformal recession less
its linear ``(dN - 1) dh`` over the nodes in contact, in L1 over ``|h|``. Without it the pin's
scar came out 10 % shallow at 100 revolutions; on the 2D block-on-ring it holds the steady
blocks to about an eighth of the revolutions reached (40 simulated to 500 m, 23 before). A block with ``e`` above
``cycle_jump.tolerance`` is rejected: the master rolls every component, the fields and the
clock back to before the extrapolation (:meth:`cosim.master.Master.checkpoint`), the recorder
forgets the windows since, and the block is redone shorter, ``dN <- dN max(0.2, 0.9 tol / e)``.
Accepted, the next block is ``dN min(growth, max(0.2, 0.9 tol / e))`` long (no longer than
the redone one right after a rejection, which keeps the lengths from see-sawing), within
``[1, max_jump]``, and no block crosses an entry of ``cycle_jump.output_cycles`` or the end
(``loading.cycles``). With ``cycle_jump.fixed_jump > 0`` every block has that length (the
published models' practice) and ``e`` is only reported. Within a window, the master's strict
convergence, rollback and step cuts apply as always.

The clock: every cycle is simulated as a whole number of the master's clock ticks
(:attr:`components.bodies.kinematics.Kinematics.cycle_ticks`: the period rounded to the nearest tick,
so any period is accepted, e.g. the exact 2 pi R / v of a ring), and the loop counts cycle starts
in ticks (integers): no time is ever summed in floating point. The rounding (at most half a
tick, a relative change of the sliding per cycle of at most 0.5 us / period) is in the
scenario's warnings and in ``summary.json``.

``results.h5`` gets ``/cycle_jump/{cycle, delta_N, t, error_estimate, rejected}`` (one row per
accepted block: the cycles reached, the block's length, the simulated time at its end (s), its
``e`` and the rejections before it) and the profiles at the block's end,
``/cycle_jump/{h_slider (J x ns), h_base (J x nb), p_slider (J x ns), p_base (J x nb)}`` (m, Pa).
``summary.json`` gets ``cycle_jump`` (:meth:`CycleJumps.summary`) and ``cycles_reached``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from components.keys import POSITIVE, Key
from components.bodies.kinematics import kinematics_from_scenario, track_average, track_volume
from components.discretisation.interface import ContactGrid, InterfaceMap
from components.discretisation.space import space_of, tangential_coordinates

THERMAL_DRIFT_LIMIT = 0.01  # change of the peak temperature per cycle / its rise above T0 (1)
SCHEMES = ("auto", "increment", "conformal")  # cycle_jump.scheme

CYCLE_JUMP_KEYS = (
    Key("cycle_jump.enabled", bool, False, "",
        "long-term wear by cycle jumping: simulate a cycle, extrapolate the wear of the next "
        "ones, repeat, up to loading.cycles (cosim/cycle_jump.py)"),
    Key("cycle_jump.tolerance", float, 0.05, "1",
        "largest error estimate e of a jump (cycle_jump.scheme); a jump above it is "
        "rejected and redone shorter",
        max=1.0, **POSITIVE),
    Key("cycle_jump.max_jump", int, 1000, "1", "longest block of cycles one jump covers",
        min=1, max=10**8),
    Key("cycle_jump.growth", float, 2.0, "1", "largest factor from one block length to the next",
        min=1.0, max=100.0),
    Key("cycle_jump.fixed_jump", int, 0, "1",
        "0: adaptive block lengths; > 0: every block this long (no error control, e reported)",
        min=0, max=10**8),
    Key("cycle_jump.start_cycles", int, 2, "1",
        "cycles simulated one by one before the first jump", min=2, max=10**6),
    Key("cycle_jump.scheme", str, SCHEMES[0], "",
        "what a jump extrapolates and its error estimate e: 'increment' (the last simulated "
        "cycle's wear increment; e: its relative change and the cycle-mean pressure's), "
        "'conformal' (continuous sliding: the stationary body worn down to its rigidly "
        "approaching counterface, by the area of the last window's wear rate, a rotating disc "
        "by the pin's wear on each of its lines; e: the extrapolated wear's error (dN - 1) "
        "|dh_k - dh_(k-1)| / 2 over the total wear |h|, or the conformal wear's difference from "
        "(dN - 1) dh over the contact (a contact not yet worn uniformly), the increment's "
        "change held to cycle_jump.stability_tolerance); 'auto': 'conformal' for "
        "loading.motion = 'continuous', else 'increment'", choices=SCHEMES),
    Key("cycle_jump.stability_tolerance", float, 0.25, "1",
        "'conformal': largest relative change of the per-cycle wear increment over a jump (a "
        "jump past the contact's healing makes the increment see-saw from block to block)",
        max=10.0, **POSITIVE),
    Key("cycle_jump.output_cycles", list[float], [], "1",
        "cycle counts the blocks land on exactly (their profiles are in results.h5), each at most "
        "loading.cycles and listed once", max=1e9, **POSITIVE),
)


def conformal_wear(gap: np.ndarray, weights: np.ndarray, area: float) -> np.ndarray:
    """The recession (m) that wears ``area`` (m^2 per depth, > 0) off a stationary body whose
    counterface approaches rigidly: ``max(0, A - gap)`` with the approach A (m) that makes
    ``weights @ recession = area`` (``gap``: m, >= 0, zero in contact; ``weights``: m)."""
    if area <= 0:
        return np.zeros_like(gap)
    order = np.argsort(gap)
    g, w = gap[order], weights[order]
    W, S = np.cumsum(w), np.cumsum(w * g)
    reached = W * np.append(g[1:], np.inf) - S  # the area worn at the next node's gap
    j = int(np.searchsorted(reached, area))
    return np.maximum(0.0, (area + S[j]) / W[j] - gap)


def jump_checks(v: dict) -> list[str]:
    """Relations between the cycle-jump keys (``v``: dotted key -> value), as messages."""
    if not v["cycle_jump.enabled"]:
        return []
    errors = []
    if v["loading.cycles"] == 0:
        errors.append("cycle_jump.enabled = true needs loading.cycles > 0 (the cycles to reach)")
    if v["cycle_jump.scheme"] == "conformal" and v["loading.motion"] != "continuous":
        errors.append(f"cycle_jump.scheme = 'conformal' needs loading.motion = 'continuous' (a "
                      f"contact that stays in place), not {v['loading.motion']!r}")
    for i, n in enumerate(v["cycle_jump.output_cycles"]):
        if n != int(n) or n > v["loading.cycles"]:
            errors.append(f"cycle_jump.output_cycles[{i}] = {n} must be a whole number of cycles "
                          f"<= loading.cycles = {v['loading.cycles']}")
        if n in v["cycle_jump.output_cycles"][:i]:
            first = v["cycle_jump.output_cycles"].index(n)
            errors.append(f"cycle_jump.output_cycles[{i}] = {n} is listed twice "
                          f"(cycle_jump.output_cycles[{first}])")
    return errors


@dataclass
class _Pending:
    """A block whose extrapolation is not accepted yet: where to return, and what it used."""

    checkpoint: dict
    cycles: int
    cycle_start: int  # clock ticks
    offsets: dict[str, np.ndarray]
    increment: dict[str, np.ndarray]
    windows: int


class CycleJumps:
    """Drives ``master`` (started by :meth:`run`) through the cycles of ``scene`` with jumps,
    recording each accepted block with ``recorder`` (:class:`cosim.results.Recorder`)."""

    def __init__(self, scene, master, recorder, checkpoints=None):
        g = scene.scenario.get
        self.checkpoints = checkpoints  # cosim.checkpoint.Checkpointer: saved between cycles
        if checkpoints is not None:
            checkpoints.boundaries = True
        self.scene, self.master, self.recorder = scene, master, recorder
        self.kinematics = k = kinematics_from_scenario(g)
        self.cycle_ticks = k.cycle_ticks  # the simulated cycle, in clock ticks
        slide = master.ticks(k.t_slide)
        #: window ends within a cycle (the triangular reversals), in ticks from its start
        self.event_offsets = [master.ticks(t) - slide for t in k.events(k.t_slide + k.cycle)]
        self.target = int(g("loading.cycles"))
        self.tolerance, self.max_jump = g("cycle_jump.tolerance"), g("cycle_jump.max_jump")
        self.growth, self.fixed = g("cycle_jump.growth"), g("cycle_jump.fixed_jump")
        self.start_cycles = g("cycle_jump.start_cycles")
        scheme = g("cycle_jump.scheme")
        self.scheme = scheme if scheme != "auto" else (
            "conformal" if k.motion == "continuous" else "increment")
        self.stability = g("cycle_jump.stability_tolerance")
        self.block = 1  # the length (cycles) of the block being judged
        self.stops = sorted({int(n) for n in g("cycle_jump.output_cycles")} | {self.target})
        self.fields = [f for f in ("h_slider", "h_base_substrate", "h_base_glass")
                       if f in master.fields]
        #: the stationary body's wear fields of continuous sliding, extrapolated conformally
        rotating = g("loading.rotating_body")
        self.conformal = [f for f in self.fields if self.scheme == "conformal"
                          and (f == "h_slider") == (rotating == "base")]
        self.weights = self._field_weights()
        #: a rotating base (a disc) under a conformally worn pin: the map of the pin's contact
        #: nodes onto the disc's, which spreads the pin's jumped wear over the disc's lines
        #: (linear whatever contact.interface_map: its weights are >= 0, so no line of the disc
        #: takes a negative share of the wear; the map is fixed, so no kink in time arises)
        self.to_disc = None
        if "h_slider" in self.conformal and len(self.fields) > 1:
            space = space_of(scene.meshes["slider"])
            along = [tangential_coordinates(space, scene.structural.contact_coordinates(b))
                     for b in ("base", "slider")]
            self.to_disc = InterfaceMap(ContactGrid(along[0], "linear"), along[1], 0.0)
        self.slider_weights = scene.contact_weights("slider")
        self.cycles, self.simulated, self.rejected = 0, 0, 0
        self.lengths: list[int] = []
        self._p_integral = 0.0  # integral of the slider's p over the running cycle (Pa s)
        self._last_window = None  # (wear fields at its start | None, at its end, its dt in s)
        self.thermal = bool(g("physics.thermal"))
        #: peak contact temperature (K) at the end of the last simulated cycle, and its change
        #: over that cycle (K); None before one (or without heat)
        self.peak_temperature: float | None = None
        self.peak_change: float | None = None
        self._just_rejected = False
        master.observers.append(self)

    # -- observer: the cycle-mean pressure ----------------------------------------------------
    def start(self, master) -> None:
        """Observer protocol: nothing to do at the start."""

    def window(self, master, record) -> None:
        """Observer protocol: add the window's pressure to the running cycle's integral; keep
        the wear fields at the window's start and end, and its length (s), for :attr:`conformal`
        jumps (the start None in a cycle's first window)."""
        self._p_integral = self._p_integral + record.dt * master.fields["p"]
        if self.conformal:
            end = {f: master.fields[f].copy() for f in self.fields}
            self._last_window = (self._last_window[1] if self._last_window else None, end,
                                 record.dt)

    def finish(self, master) -> None:
        """Observer protocol: nothing to do at the end."""

    def _peak_temperature(self) -> float:
        """The highest contact temperature (K) of either body now (T0 without heat)."""
        fields = self.master.fields
        return max((float(np.max(fields[f])) for f in ("T_slider", "T_base") if f in fields),
                   default=self.scene.T0)

    def thermal_warning(self) -> str | None:
        """The warning of a jumped run with heat (module docstring), None without heat."""
        if not self.thermal:
            return None
        text = ("cycle jumping with physics.thermal = true holds the temperature field over each "
                "jump (only the simulated cycles heat the bodies)")
        if self.peak_change is None:
            return text + "; no cycle was simulated"
        rise = self.peak_temperature - self.scene.T0
        share = abs(self.peak_change) / rise if rise > 0 else math.inf
        text += (f": the peak contact temperature changed by {self.peak_change:+.3g} K over the "
                 f"last simulated cycle (to {self.peak_temperature:.6g} K, "
                 f"{100 * share:.3g} % of its rise above T0 = {self.scene.T0:g} K)")
        if share > THERMAL_DRIFT_LIMIT:
            return text + ("; the run is far from thermal steady state: its temperatures, and "
                           "the wear of temperature-dependent laws, are those of the cycles "
                           "simulated, not of the cycles reached")
        return text + f"; within {100 * THERMAL_DRIFT_LIMIT:g} % of a thermal steady state"

    def _field_weights(self) -> dict[str, np.ndarray]:
        """Contact weights (m) of the nodes of each wear field."""
        w_b = self.scene.contact_weights("base")
        out = {"h_slider": self.scene.contact_weights("slider"),
               **{f"h_base_{region}": w_b[idx] for region, idx in self.scene.regions.items()}}
        return {f: out[f] for f in self.fields}

    # -- the loop -------------------------------------------------------------------------
    def run(self, resume: tuple[dict, dict] | None = None) -> dict:
        """Run from t = 0 to ``loading.cycles`` cycles; returns :meth:`summary`. ``resume``: go
        on from a checkpoint's (meta, arrays) (:mod:`cosim.checkpoint`) instead. The cycles
        start on whole clock ticks: ``start`` counts ticks, a time is only ever made from it."""
        m, k = self.master, self.kinematics
        try:
            m.start(0.0)
            if resume is None:
                m.advance(k.t_slide)
                start, length, pending, previous, rejected_here = m.time_ticks, 1, None, None, 0
            else:  # the pending jump's tokens first: deserializing rebuilds their geometry
                start, length, pending, previous, rejected_here = self._load(*resume)
                m.load_run_state(*resume)
            while self.cycles < self.target:
                if self.checkpoints is not None:
                    self.checkpoints.boundary(m, lambda: self._state(
                        start, length, pending, previous, rejected_here))
                before = {f: m.fields[f].copy() for f in self.fields}
                peak_before = self._peak_temperature()
                m.add_event_ticks([start + o for o in self.event_offsets])
                self._p_integral, self._last_window = 0.0, None
                start += self.cycle_ticks
                m.advance_ticks(start)
                self.simulated += 1
                increment = self._increment(before)
                if self.thermal:
                    self.peak_temperature = self._peak_temperature()
                    self.peak_change = self.peak_temperature - peak_before
                p_mean = self._p_integral / k.cycle
                self.block = length
                error = self.change(previous, increment, p_mean) if previous else math.inf
                if pending is not None and not self.fixed and error > self.tolerance:
                    self.rejected += 1
                    self._just_rejected = True
                    rejected_here += 1
                    m.rollback(pending.checkpoint)
                    self.recorder.rollback(pending.windows)
                    self.scene.offsets = {f: v.copy() for f, v in pending.offsets.items()}
                    self.cycles, start = pending.cycles, pending.cycle_start
                    self.simulated -= 1
                    length = max(1, math.floor(length * max(0.2, 0.9 * self.tolerance / error)))
                    if length > 1:
                        self._extrapolate(pending.increment, length)
                    else:
                        m.release(pending.checkpoint)
                        pending = None
                    continue
                if pending is not None:
                    m.release(pending.checkpoint)
                    pending = None
                self.cycles += 1
                self.lengths.append(length)
                self._record(length, error, rejected_here)
                grow = not self._just_rejected
                self._just_rejected = False
                rejected_here, previous = 0, (increment, p_mean)
                if self.cycles >= self.target:
                    break
                length = self._next_length(length, error, grow)
                if length > 1:
                    pending = _Pending(m.checkpoint(), self.cycles, start,
                                       {f: v.copy() for f, v in self.scene.offsets.items()},
                                       increment, len(m.windows))
                    self._extrapolate(increment, length)
            m.finish()
        finally:
            m.release_states()
        return self.summary()

    # -- checkpoints (cosim/checkpoint.py): the loop's state between two cycles ---------------
    def _state(self, start: int, length: int, pending: _Pending | None, previous,
               rejected_here: int) -> tuple[dict, dict[str, np.ndarray]]:
        """The loop's state as (JSON-able values, arrays ``jump.*``), with the pending jump's
        master checkpoint (serialized tokens) and the rows of ``/cycle_jump`` recorded."""
        arrays = {f"jump.offset.{f}": np.asarray(v) for f, v in self.scene.offsets.items()}
        meta = {"cycle_start": start, "length": length, "rejected_here": rejected_here,
                "cycles": self.cycles, "simulated": self.simulated, "rejected": self.rejected,
                "lengths": list(self.lengths), "just_rejected": self._just_rejected,
                "rows": self.recorder.rows("cycle_jump"), "previous": previous is not None,
                "peak_temperature": self.peak_temperature, "peak_change": self.peak_change,
                "pending": None}
        if previous is not None:
            arrays.update({f"jump.previous.{f}": v for f, v in previous[0].items()})
            arrays["jump.previous_p"] = previous[1]
        if pending is not None:
            master_meta, more = self.master.checkpoint_state(pending.checkpoint, "jump.pending.")
            arrays.update(more)
            arrays.update({f"jump.pending_offset.{f}": np.asarray(v)
                           for f, v in pending.offsets.items()})
            arrays.update({f"jump.pending_increment.{f}": v for f, v in pending.increment.items()})
            meta["pending"] = {"master": master_meta, "cycles": pending.cycles,
                               "cycle_start": pending.cycle_start, "windows": pending.windows}
        return meta, arrays

    def _load(self, meta: dict, arrays: dict):
        """Take back a :meth:`_state` (``meta["driver"]``); returns the loop's locals."""
        d = meta["driver"]

        def table(prefix: str) -> dict[str, np.ndarray]:
            return {k[len(prefix):]: np.array(v) for k, v in arrays.items() if k.startswith(prefix)}

        self.scene.offsets = table("jump.offset.")
        self.cycles, self.simulated, self.rejected = d["cycles"], d["simulated"], d["rejected"]
        self.lengths, self._just_rejected = list(d["lengths"]), d["just_rejected"]
        self.peak_temperature, self.peak_change = d["peak_temperature"], d["peak_change"]
        previous = (table("jump.previous."), np.array(arrays["jump.previous_p"])) \
            if d["previous"] else None
        pending = None
        if d["pending"] is not None:
            p = d["pending"]
            pending = _Pending(self.master.load_checkpoint_state(p["master"], arrays,
                                                                 "jump.pending."),
                               p["cycles"], p["cycle_start"], table("jump.pending_offset."),
                               table("jump.pending_increment."), p["windows"])
        return d["cycle_start"], d["length"], pending, previous, d["rejected_here"]

    def _next_length(self, length: int, error: float, grow: bool = True) -> int:
        """Length of the next block after one of ``length`` cycles with error estimate ``error``
        (not longer, if ``grow`` is false: right after a rejection)."""
        if self.fixed:
            new = self.fixed
        elif self.simulated < self.start_cycles or not math.isfinite(error):
            new = 1
        else:
            factor = min(self.growth if grow else 1.0,
                         max(0.2, 0.9 * self.tolerance / max(error, 1e-300)))
            new = max(1, min(self.max_jump, math.floor(length * factor)))
        stop = next(n for n in self.stops if n > self.cycles)
        return max(1, min(new, stop - self.cycles))

    def _extrapolate(self, increment: dict[str, np.ndarray], length: int) -> None:
        """Add the wear of ``length - 1`` cycles of ``increment`` (m per cycle) to the fields and
        the scene's offsets; the predictor and the acceleration restart from the new fields."""
        m = self.master
        extra = {f: (length - 1) * d for f, d in increment.items()}
        for f in self.conformal:
            w = self.weights[f]
            extra[f] = conformal_wear(self._gap(f), w, float(w @ extra[f]))
        if self.to_disc is not None:
            extra.update(self._disc_wear(extra["h_slider"], increment))
        for f, e in extra.items():
            self.scene.offsets[f] = self.scene.offsets.get(f, 0.0) + e
            m.fields[f] = m.fields[f] + e
        m.fields_changed()
        self.cycles += length - 1

    def _disc_wear(self, pin: np.ndarray, increment: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The rotating base's (a disc's) recession (m) over a block whose conformal pin wear is
        ``pin`` (m): each line z of the disc recedes by the pin's worn volume over that line
        (mapped conservatively onto the disc's nodes) over its track, ``track_average``, times
        the ratio of the disc's worn volume to the pin's in the last window's ``increment`` (the
        wear laws' ratio: exact for laws linear in p |v|). So the disc wears from the same
        contact as the pin over the jump, not from the last window's pressure, which the pin's
        conformal wear changes; its worn volume is the last window's, ``dN - 1`` times."""
        w_s = self.weights["h_slider"]
        rate = float(w_s @ increment["h_slider"])
        volume = self.to_disc.to_base(w_s * pin)  # m^3 per disc node
        out = {}
        for f in self.fields:
            if f == "h_slider":
                continue
            idx = self.scene.regions[f[len("h_base_"):]]
            lines, lengths = self.scene.track("base", idx)
            ratio = track_volume(increment[f], lines, lengths) / rate if rate > 0 else 0.0
            w = self.weights[f]
            out[f] = ratio * track_average(w, volume[idx] / w, lines, lengths)
        return out

    def _increment(self, before: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The simulated cycle's wear increment (m per cycle) from the fields ``before`` it; for
        :attr:`conformal` jumps its last window's, per cycle (the contact stays in place, and
        that window has neither the nodes the jump brought into contact, which slide only from
        the next window on, nor the unevenness the cycle's first window heals)."""
        fields = self.master.fields
        if not self.conformal or self._last_window is None or self._last_window[0] is None:
            return {f: fields[f] - before[f] for f in self.fields}
        start, end, dt = self._last_window
        return {f: (end[f] - start[f]) * (self.kinematics.cycle / dt) for f in self.fields}

    def _gap(self, f: str) -> np.ndarray:
        """The normal gap (m, >= 0) at the nodes of wear field ``f`` now: the structural one of
        the slider's contact nodes, interpolated at the base's (continuous sliding: X = 0)."""
        gap = np.maximum(self.master.fields["gap"], 0.0)
        if f == "h_slider":
            return gap
        xs = self.scene.contact_x("slider")
        order = np.argsort(xs)
        xb = self.scene.contact_x("base")[self.scene.regions[f[len("h_base_"):]]]
        return np.interp(xb, xs[order], gap[order])

    def change(self, previous, increment: dict[str, np.ndarray], p: np.ndarray) -> float:
        """The error estimate ``e`` (:attr:`scheme`; module docstring) of a block of
        :attr:`block` cycles from the last accepted cycle's ``previous = (increment, p)`` and
        this cycle's (p: the cycle-mean slider pressure)."""
        old_increment, old_p = previous
        changed = self.increment_change(old_increment, increment)
        if self.scheme == "conformal":
            return max(self.wear_error(old_increment, increment), self.nonconformity(increment),
                       changed * self.tolerance / self.stability)
        w = self.slider_weights
        if float(w @ np.abs(p)) > 0:
            return max(changed, float(w @ np.abs(p - old_p)) / float(w @ np.abs(p)))
        return changed

    def _norms(self, old: dict[str, np.ndarray], new: dict[str, np.ndarray]):
        """Per wear field: the weighted L1 norms (m^2 per depth) of ``new - old``, of ``new`` and
        of the field now."""
        for f, d in new.items():
            w = self.weights[f]
            yield (float(w @ np.abs(d - old[f])), float(w @ np.abs(d)),
                   float(w @ np.abs(self.master.fields[f])))

    def increment_change(self, old: dict[str, np.ndarray], new: dict[str, np.ndarray]) -> float:
        """The largest relative change ``|dh_k - dh_(k-1)| / |dh_k|`` over the wear fields (0
        where none wore)."""
        return max((c / size for c, size, _ in self._norms(old, new) if size > 0), default=0.0)

    def wear_error(self, old: dict[str, np.ndarray], new: dict[str, np.ndarray]) -> float:
        """``(dN - 1) |dh_k - dh_(k-1)| / (2 |h|)`` of the block of :attr:`block` cycles just
        simulated: its extrapolated wear's error over the wear, the largest over the fields."""
        return max((0.5 * (self.block - 1) * c / total
                    for c, _, total in self._norms(old, new) if total > 0), default=0.0)

    def nonconformity(self, increment: dict[str, np.ndarray]) -> float:
        """The :attr:`conformal` jump's error where the contact does not yet wear uniformly: over
        a block of :attr:`block` cycles of ``increment`` (m per cycle), the weighted L1 norm of
        its conformal recession (every contact node worn by the same approach) less the
        increment's ``(dN - 1) dh`` on the nodes in contact now (gap <= 0), over the total wear
        ``|h|``; the largest over the conformal fields (0 for a block of one cycle)."""
        out = 0.0
        for f in self.conformal:
            w, gap, dh = self.weights[f], self._gap(f), (self.block - 1) * increment[f]
            total = float(w @ np.abs(self.master.fields[f]))
            if total > 0:
                touching = gap <= 0
                uneven = np.abs(conformal_wear(gap, w, float(w @ dh)) - dh)[touching]
                out = max(out, float(w[touching] @ uneven) / total)
        return out

    def _record(self, length: int, error: float, rejected: int) -> None:
        sc, fl = self.scene, self.master.fields
        self.recorder.append_rows("cycle_jump", {
            "cycle": self.cycles, "delta_N": length, "t": self.master.time,
            "error_estimate": error if math.isfinite(error) else np.nan, "rejected": rejected,
            "h_slider": sc.h_slider(fl), "h_base": sc.h_base(fl), "p_slider": fl["p"],
            "p_base": fl["p_base"]})

    def summary(self) -> dict:
        """``cycle_jump`` of summary.json: cycles reached and simulated, accepted blocks, jumps
        (blocks longer than one cycle), rejected jumps, the longest and the last block length,
        the tolerance, the fixed length (0: adaptive), the simulated cycle's duration (s, whole
        clock ticks) and how much longer it is than the exact period (s); whether the
        temperature is held over the jumps (``temperature_held``: physics.thermal), the peak
        contact temperature at the end of the last simulated cycle and its change over that
        cycle (K; None without heat), and the thermal warning (None: none)."""
        k = self.kinematics
        return {"cycles_reached": self.cycles, "cycles_simulated": self.simulated,
                "blocks": len(self.lengths), "jumps": sum(n > 1 for n in self.lengths),
                "rejected": self.rejected, "delta_N_max": max(self.lengths, default=0),
                "delta_N_last": self.lengths[-1] if self.lengths else 0,
                "tolerance": self.tolerance, "fixed_jump": self.fixed,
                "period_s": k.cycle, "period_rounding_s": k.cycle_rounding,
                "temperature_held": self.thermal, "peak_temperature_K": self.peak_temperature,
                "peak_temperature_change_K": self.peak_change, "warning": self.thermal_warning()}

