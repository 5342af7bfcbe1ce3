"""The progress display of long runs (offline and chain)."""

from __future__ import annotations

import sys
import time

# Off a terminal, at least a line a minute: CI services stop a job that prints nothing for a
# while (CircleCI's no_output_timeout is 10 min by default), and a tenth of a simulated day's
# soak takes 15-25 minutes here.
LINE_EVERY_WALL_S = 60.0


class Progress:
    """Progress on stderr: simulated time, real-time factor, current beta. A bar redrawn in
    place on a terminal; otherwise a line every tenth of the run and at least one a minute of
    wall time (logs stay readable, and a long run is never silent for long)."""

    def __init__(self, duration: float, enabled: bool):
        self.duration, self.enabled = duration, enabled
        self.tty = sys.stderr.isatty()
        self.start = time.perf_counter()
        self.last_draw = -1.0
        self.next_line = 0.0
        self.last_line = self.start

    def __call__(self, t: float, beta_deg: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        text = (f"{t:7.0f}/{self.duration:.0f} s  {t / max(now - self.start, 1e-9):5.0f}x "
                f"real time  beta {beta_deg:6.3f} deg")
        if self.tty and (now - self.last_draw >= 0.2 or t >= self.duration):
            self.last_draw = now
            bar = "#" * int(30 * min(t, self.duration) / self.duration)
            sys.stderr.write(f"\r[{bar:<30}] {text}")
            sys.stderr.flush()
        elif not self.tty and (t >= self.next_line or now - self.last_line >= LINE_EVERY_WALL_S):
            if t >= self.next_line:
                self.next_line += self.duration / 10.0
            self.last_line = now
            sys.stderr.write(f"  {text}\n")

    def restart(self) -> None:
        """Counts the real-time factor from now (after the processes have started)."""
        self.start = time.perf_counter()

    def close(self) -> None:
        if self.enabled and self.tty:
            sys.stderr.write("\n")
