"""Helpers for tests that run ``dynplate`` in a child process and stop it from outside (SIGKILL,
SIGTERM) at a moment of the run, as a batch scheduler or a user would."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from dynplate.io.trajectory import read_attributes

ENVIRONMENT = {**os.environ, "PYTHONUNBUFFERED": "1"}


def start(*arguments: str) -> subprocess.Popen:
    """``python -m dynplate.cli ARGUMENTS`` in a child process (output captured)."""
    return subprocess.Popen(
        [sys.executable, "-m", "dynplate.cli", *arguments],
        env=ENVIRONMENT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def wait_for_rows(process: subprocess.Popen, path: Path, rows: int = 2, timeout: float = 180.0) -> bool:
    """Wait until the committed file at ``path`` holds ``rows`` rows (True), or the process ends or
    the time runs out (False)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and process.poll() is None:
        if path.exists():
            try:
                if read_attributes(path)[1] >= rows:
                    return True
            except (OSError, KeyError):
                pass
        time.sleep(0.02)
    return False


def stop(process: subprocess.Popen, signal_number: int = signal.SIGKILL) -> tuple[int, str, str]:
    """Send ``signal_number`` and wait: (exit status, stdout, stderr)."""
    process.send_signal(signal_number)
    out, err = process.communicate(timeout=120)
    return process.returncode, out, err
