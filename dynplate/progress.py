"""A text progress bar on standard error, drawn only when that is a terminal."""

import sys
import time
from typing import TextIO


class ProgressBar:
    """Call with (fraction done, status text); ``close()`` ends the line."""

    def __init__(self, label: str, *, stream: TextIO | None = None, width: int = 30):
        self.label, self.width = label, width
        self.stream = sys.stderr if stream is None else stream  # looked up now, not at import
        self.enabled = not self.stream.closed and self.stream.isatty()
        self.start = time.perf_counter()

    def __call__(self, fraction: float, status: str) -> None:
        if not self.enabled:
            return
        fraction = min(max(fraction, 0.0), 1.0)
        filled = int(round(self.width * fraction))
        elapsed = time.perf_counter() - self.start
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {100 * fraction:5.1f}%  {status}  {elapsed:6.1f}s ")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
