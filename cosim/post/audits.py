"""The run's audits, from its recorded series (docs/design.md section 6): mass, heat, partition.

Each takes the per-window arrays that ``results.h5`` holds (:mod:`cosim.results`), so the run's
summary and a summary rebuilt from the file alone (:mod:`cosim.post.report`) compute the same numbers.

- **Mass**: ALE mesh area lost against ``integral of h dx`` (trapezoidal), at the end, the
  largest relative mismatch over the worn bodies.
- **Heat** (an energy balance): in every window, the frictional heat generated,
  ``dt integral of mu p |v|``, plus what the ALE mesh-velocity term brings in and what a rotating
  body's material flow advects in less what it advects out, against the change
  of heat stored in both bodies (in the thermal component's time scheme's own discrete form) plus
  what left through boundaries; ``sum |residual| / sum generated``. It holds to round-off when the
  code is right (a flux not applied, a leaking boundary, a stale factorisation break it).
- **Partition**: ``sum dt |Q_slider + Q_base - integral of mu p |v||`` over the generated heat:
  the split of Eqs. 20-21 adds up.

The heat and partition audits are 0 in an isothermal scene (no thermal component, no heat).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

#: /global series (W/m, J/m per window) that the heat audit reads; see docs/outputs.md
HEAT_SERIES = ("heat_slider", "heat_base", "heat_friction", "heat_step_stored", "heat_step_lost",
               "heat_step_mesh", "heat_step_advected_in", "heat_step_advected_out")


def mass_audit(swept: Mapping[str, float], worn: Mapping[str, float]) -> float:
    """Largest ``|swept - worn| / worn`` over the bodies that wore (areas in m^2); 0 if none."""
    errors = [abs(swept[b] - worn[b]) / worn[b] for b in worn if worn[b] > 0]
    return max(errors, default=0.0)


def heat_audit(dt: np.ndarray, series: Mapping[str, np.ndarray]) -> float:
    """Energy balance: ``sum_n |dt_n Q_n + mesh_n + in_n - out_n - stored_n - lost_n| / sum_n
    dt_n Q_n`` with ``Q`` the frictional power (W/m) and the per-window heats (J/m) of
    ``series`` (``in``, ``out``: advected by a rotating body's material flow); 0 if no heat was
    generated."""
    generated = dt * series["heat_friction"]
    residual = (generated + series["heat_step_mesh"] + series["heat_step_advected_in"]
                - series["heat_step_advected_out"] - series["heat_step_stored"]
                - series["heat_step_lost"])
    total = float(np.sum(generated))
    return float(np.sum(np.abs(residual))) / total if total > 0 else 0.0


def partition_audit(dt: np.ndarray, series: Mapping[str, np.ndarray]) -> float:
    """``sum dt |Q_slider + Q_base - Q| / sum dt Q`` (W/m rates); 0 if no heat was generated."""
    total = float(np.sum(dt * series["heat_friction"]))
    split = series["heat_slider"] + series["heat_base"] - series["heat_friction"]
    return float(np.sum(dt * np.abs(split))) / total if total > 0 else 0.0

