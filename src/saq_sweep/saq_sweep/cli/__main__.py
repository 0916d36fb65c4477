"""``python -m saq_sweep.cli``: the ``saq`` command."""

import sys

from saq_sweep.cli import main

sys.exit(main())
