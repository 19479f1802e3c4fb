"""Progress bars on standard error (tqdm), drawn only when that is a terminal.

:class:`ProgressBar` is what the long runs report to: called with (fraction done, status text), the
interface of ``simulate``'s and the branch tracker's ``progress`` arguments. Sweeps count points with
tqdm directly (:mod:`dynplate.sweeps.definition`).
"""

import sys
from typing import TextIO

from tqdm import tqdm

STEPS = 1000  # resolution of the fraction shown


class ProgressBar:
    """Call with (fraction done, status text); ``close()`` ends the line."""

    def __init__(self, label: str, *, stream: TextIO | None = None):
        stream = sys.stderr if stream is None else stream  # looked up now, not at import
        self.enabled = not stream.closed and stream.isatty()
        self._bar = tqdm(
            total=STEPS,
            desc=label,
            file=stream,
            disable=not self.enabled,
            leave=True,
            bar_format="{desc} {percentage:5.1f}%|{bar:30}| {elapsed}{postfix}",
        )

    def __call__(self, fraction: float, status: str) -> None:
        if not self.enabled:
            return
        self._bar.n = round(STEPS * min(max(fraction, 0.0), 1.0))
        self._bar.set_postfix_str(status, refresh=False)
        self._bar.refresh()

    def close(self) -> None:
        self._bar.close()
