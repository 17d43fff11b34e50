"""The component contract: one protocol for native and FMU components.

Modelled on FMI co-simulation. The master sets inputs, steps, reads outputs,
and rolls back through opaque state tokens; it never knows whether it drives
an FMU. All values are numpy arrays in SI units (see each port's ``unit``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True)
class Port:
    """One input or output field of a component.

    name: field name the master uses (``p``, ``T``, ``h``, ...).
    location: where the values live (``slider.contact``, ``base.contact``, ...).
    shape: array shape of the values.
    unit: SI unit of the values (``Pa``, ``K``, ``m``, ``m/s``, ``1``).
    """

    name: str
    location: str
    shape: tuple[int, ...]
    unit: str
    description: str = ""


class ComponentError(RuntimeError):
    """A component failed; the message names the component and the cause."""


@runtime_checkable
class Component(Protocol):
    """What the master needs from every component."""

    name: str
    inputs: tuple[Port, ...]
    outputs: tuple[Port, ...]
    supports_rollback: bool

    def initialize(self, t0: float) -> None:
        """Enter the initial state at time ``t0`` (s)."""

    def set_inputs(self, values: Mapping[str, np.ndarray]) -> None:
        """Set some or all inputs, by port name, for the next step."""

    def do_step(self, t: float, dt: float) -> None:
        """Advance from ``t`` to ``t + dt`` (s)."""

    def get_outputs(self) -> dict[str, np.ndarray]:
        """Current outputs by port name (copies: the caller may keep them)."""

    def save_state(self) -> Any:
        """Snapshot the full state; returns an opaque token."""

    def restore_state(self, token: Any) -> None:
        """Return to a state saved by ``save_state`` (the token stays valid)."""

    def release_state(self, token: Any) -> None:
        """Free a token that will not be restored again."""

    def terminate(self) -> None:
        """Release every resource; the component cannot be used afterwards."""
