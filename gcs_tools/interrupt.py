"""Ctrl-C taken between steps, never inside compiled code.

A KeyboardInterrupt raised while Numba code runs (or while it loads its cache) surfaces as a
SystemError from deep inside the dispatcher, not as the interrupt it was; raised inside the
MCAP writer it leaves half a record in the log. So a long loop in the main thread swaps SIGINT
for a flag and looks at the flag between steps.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager


@contextmanager
def deferred_interrupt() -> Iterator[Callable[[], bool]]:
    """Yields `interrupted()`: True once Ctrl-C has been pressed inside the block. Outside the
    main thread (where signals cannot be caught) it is always False and Ctrl-C acts as usual."""
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    presses: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: presses.append(signum))
    try:
        yield lambda: bool(presses)
    finally:
        signal.signal(signal.SIGINT, previous)
