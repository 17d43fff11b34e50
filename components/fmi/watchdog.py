"""The FMU watchdog: a C call of an FMU that does not return within a time limit ends the process,
after a callback has saved what was computed.

A hung FMU cannot be interrupted from Python: the call never returns to the interpreter. But
ctypes releases the GIL for the length of a foreign call, so another thread can still run
Python while the main thread is stuck in the FMU. :func:`watch` arms the watchdog for a
``with`` block: a daemon thread that looks every ``limit_s / 4`` (at most every second) at the
C call in progress. Every C call of :class:`~components.fmi.adapter.FmiModel` goes through
:meth:`FmiModel._call <components.fmi.adapter.FmiModel._call>`, which puts a ticket
``(model, function)`` into :data:`RUNNING` before the call and takes it out after (a list
append and pop: with a watchdog armed, a ``do_step`` of the 7-point FMI 2.0 test FMU, 14 C
calls, took 50 us instead of 40 us, about 0.7 us more per call, best of 6 on a loaded 2-core
machine; with none armed, one test of :data:`ARMED` per call).
When the same ticket has been there for ``limit_s`` (the call has run between ``limit_s`` and
``1.25 limit_s``), the thread takes it out itself: ``list.pop`` is atomic, so exactly one of
the two threads gets the ticket. If the main thread gets it, the call returned and the run goes
on; if the watchdog gets it, it calls ``on_timeout(message)`` (the message names the FMU, the
function and the limit: e.g. flush the results, write the summary; it may return the text to
print instead) and ends the process with ``os._exit(EXIT_CODE)`` after printing the message to
stderr. A call that returns while that happens finds no ticket and waits for the end
(:func:`halt`): the main thread never runs on beside ``on_timeout``.

What ``on_timeout`` may touch: the watchdog takes a ticket only while one is in
:data:`RUNNING`, i.e. while the main thread is between the append and the pop of
``FmiModel._call`` -- inside the C call, or in the few lines of ``_call`` around it, never
inside h5py or a component's Python code; from then on the main thread runs no other Python
(it stays in C, or returns into :func:`halt`) but the FMU's logger callback, which only appends
to the model's message list. So ``on_timeout`` may use what the main thread
left between two operations (write and close an open h5py file, read the master's records) --
but must not call into an FMU (the hung call may hold its library's state) nor terminate the
components. One race is benign: if the call the watchdog saw returns, and the next begins,
between the watchdog's last look and its ``pop``, the watchdog takes the next call's ticket and
ends the run for the call it saw, which had run past ``limit_s`` (the main thread is again
inside ``_call``).

C calls do not nest (the FMU's logger callback makes none), and the watchdog serves the thread
that armed it; one watchdog is armed at a time in a process.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

EXIT_CODE = 1  # the exit status of a process ended by the watchdog (a failed run)
MAX_POLL_S = 1.0  # the longest time between two looks at the call in progress

#: the tickets ``(model, function)`` of the C calls in progress (one at most)
RUNNING: list[tuple] = []
#: a watchdog is armed (the adapter hands out tickets only then)
ARMED = [False]


@contextmanager
def watch(limit_s: float, on_timeout: Callable[[str], str | None],
          what: str = "the FMU watchdog's limit") -> Iterator[None]:
    """Arm the watchdog for the block: a C call running past ``limit_s`` (s; 0: no watchdog)
    ends the process after ``on_timeout(message)`` (which may return the text to print
    instead); ``what`` names the limit in the message (e.g. the scenario key)."""
    if not limit_s:
        yield
        return
    if ARMED[0]:
        raise RuntimeError("an FMU watchdog is already armed in this process")
    stop = threading.Event()
    thread = threading.Thread(target=_watch, args=(float(limit_s), on_timeout, what, stop),
                              name="fmu-watchdog", daemon=True)
    RUNNING.clear()
    ARMED[0] = True
    thread.start()
    try:
        yield
    finally:
        ARMED[0] = False
        stop.set()
        thread.join()


def _watch(limit_s: float, on_timeout: Callable[[str], str | None], what: str,
           stop: threading.Event) -> None:
    seen, since = None, 0.0  # the ticket seen at the last look, and when it was first seen
    while not stop.wait(min(limit_s / 4, MAX_POLL_S)):
        ticket = RUNNING[-1] if RUNNING else None
        now = time.monotonic()
        if ticket is None or ticket is not seen:  # seen is held: no new ticket has its id
            seen, since = ticket, now
            continue
        if now - since < limit_s:
            continue
        try:
            RUNNING.pop()
        except IndexError:  # the call has just returned
            seen = None
            continue
        model, function = ticket
        message = str(model.error(f"{function} did not return within {what} = {limit_s:g} s"))
        try:
            message = on_timeout(message) or message
        except BaseException as exc:  # noqa: BLE001 -- the process ends regardless
            message += f" (saving what was computed failed: {type(exc).__name__}: {exc})"
        print(f"tribosim: error: {message}", file=sys.stderr, flush=True)
        os._exit(EXIT_CODE)


def halt() -> None:
    """The main thread's end after the watchdog took its call over: wait for ``os._exit``."""
    threading.Event().wait()
