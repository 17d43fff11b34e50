"""A one-line progress display for long runs (a master observer), written to stderr."""

from __future__ import annotations

import sys
import time


class Progress:
    """Shows windows done, simulated time, ETA and the last window's iterations.

    Redraws at most every ``interval`` seconds; on a terminal it rewrites one line, otherwise
    (logs, CI) it prints a line at each redraw.
    """

    def __init__(self, t_end: float, interval: float = 0.5, stream=None):
        self.t_end, self.interval = t_end, interval
        self.stream = stream or sys.stderr
        self._tty = getattr(self.stream, "isatty", lambda: False)()

    def start(self, master) -> None:
        self._t0 = self._last = time.perf_counter()

    def window(self, master, record) -> None:
        now = time.perf_counter()
        if now - self._last < self.interval:
            return
        self._last = now
        self._show(master, record, now)

    def finish(self, master) -> None:
        if master.windows:
            self._show(master, master.windows[-1], time.perf_counter())
        if self._tty:
            self.stream.write("\n")

    def _show(self, master, record, now) -> None:
        t = record.t + record.dt
        elapsed = now - self._t0
        eta = elapsed * (self.t_end - t) / t if t > 0 else float("nan")
        text = (f"window {len(master.windows)}  t = {t:.3f} / {self.t_end:g} s  "
                f"iterations {record.iterations}  rejected {master.rejected}  "
                f"elapsed {elapsed:.1f} s  ETA {eta:.1f} s")
        self.stream.write(("\r" + text) if self._tty else text + "\n")
        self.stream.flush()
