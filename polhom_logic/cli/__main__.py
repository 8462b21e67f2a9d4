"""``python -m polhom_logic.cli ...`` runs the ``polhom`` command (as ``benchmarks/bench_lifelong.py`` does)."""

import sys

from . import console_main

if __name__ == "__main__":
    sys.exit(console_main())
