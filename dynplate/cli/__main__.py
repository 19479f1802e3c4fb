"""``python -m dynplate.cli``: the ``dynplate`` command."""

from dynplate.cli import run

run()
