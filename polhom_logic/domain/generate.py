"""Moved to :mod:`polhom_logic.domain.grid.generate`; this name keeps old imports working."""

from .grid.generate import *  # noqa: F401,F403
from .grid.generate import __all__  # noqa: F401
