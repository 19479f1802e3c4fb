"""``python -m dynplate.cli``: the ``dynplate`` command."""

import sys

from dynplate.cli import main

sys.exit(main())
