"""``python -m saq_sweep.cli``: the ``saq`` command."""

import sys

from saq_sweep.cli import main

if __name__ == "__main__":  # not when Dask's spawned workers import it as __mp_main__
    sys.exit(main())
