"""The progress bar (tqdm): drawn on a terminal with the label, the fraction and the status; silent
when standard error is not a terminal (CI logs, pipes)."""

import io

from dynplate.runtime.progress import ProgressBar


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_bar_draws_on_a_terminal_and_stays_silent_elsewhere():
    terminal = Terminal()
    bar = ProgressBar("simulate scene.toml", stream=terminal)
    bar(0.25, "t = 50, half turns = 1")
    bar(1.5, "done")  # clipped to 100 %
    bar.close()
    text = terminal.getvalue()
    assert "simulate scene.toml" in text and " 25.0%" in text and "half turns = 1" in text
    assert "100.0%" in text and "150" not in text
    pipe = io.StringIO()
    quiet = ProgressBar("simulate", stream=pipe)
    quiet(0.5, "status")
    quiet.close()
    assert pipe.getvalue() == ""
