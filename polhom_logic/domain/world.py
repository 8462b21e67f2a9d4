"""Moved to :mod:`polhom_logic.domain.grid.world`; this name keeps old imports working."""

from .grid.world import *  # noqa: F401,F403
from .grid.world import __all__  # noqa: F401
