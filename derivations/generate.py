"""Regenerate ``src/higsym/_generated/`` and ``derivations/latex/`` from the SymPy derivations.

    python derivations/generate.py           # verify, then write (nothing is written if a check fails)
    python derivations/generate.py --check   # exit 1 with a unified diff if a checked-in file differs

The work is done by :mod:`higsym.symbolic.emit` (also ``higsym emit``).
"""

import sys

from higsym.symbolic.emit import main

if __name__ == "__main__":
    sys.exit(main())
