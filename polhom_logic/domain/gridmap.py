"""Moved to :mod:`polhom_logic.domain.grid.gridmap`; this name keeps old imports working."""

from .grid.gridmap import *  # noqa: F401,F403
from .grid.gridmap import __all__  # noqa: F401
