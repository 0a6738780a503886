"""The live progress line of a run, on stderr.

On a terminal one line is rewritten in place with ``\\r``; otherwise (CI logs, files) a plain line
is printed every ``every`` batches and after the last one.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


def format_duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    if hours:
        return f"{hours}h{minutes:02d}m"
    if minutes:
        return f"{minutes}m{secs:02d}s"
    return f"{secs}s"


class Progress:
    """Tracks the rate of this session's trials and prints the progress line."""

    def __init__(
        self,
        budget: int,
        *,
        enabled: bool = True,
        every: int = 1,
        stream: TextIO | None = None,
        clock=time.monotonic,
    ):
        self.budget = budget
        self.enabled = enabled
        self.every = max(1, int(every))
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.clock = clock
        self.start = clock()
        self.start_trials: int | None = None
        self.batches = 0
        self.width = 0

    def line(
        self, done: int, successes: int, failures: int, crashes: int, phase: str, best: float | None
    ) -> str:
        if self.start_trials is None:
            self.start_trials = done
        elapsed = self.clock() - self.start
        ran = done - self.start_trials
        rate = ran / elapsed if elapsed > 0 and ran > 0 else None
        eta = "?" if rate is None else format_duration((self.budget - done) / rate)
        parts = [f"trials {done}/{self.budget}", f"success {successes}", f"failure {failures}"]
        if crashes:
            parts.append(f"(crashed/timed out {crashes})")
        parts.append(f"phase {phase}")
        parts.append("best -" if best is None else f"best {best:.4g}")
        parts.append("- trials/s" if rate is None else f"{rate:.3g} trials/s")
        parts.append(f"ETA {eta}")
        return " | ".join(parts)

    def begin(self, done: int) -> None:
        """Mark where this session started (trials resumed from the log are not in the rate)."""
        self.start = self.clock()
        self.start_trials = done

    def update(self, *, final: bool = False, **fields) -> None:
        self.batches += 1
        if not self.enabled:
            return
        text = self.line(**fields)
        if self.tty:
            pad = " " * max(0, self.width - len(text))
            self.width = len(text)
            self.stream.write("\r" + text + pad + ("\n" if final else ""))
        elif final or self.batches % self.every == 0:
            self.stream.write(text + "\n")
        self.stream.flush()
