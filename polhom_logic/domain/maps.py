"""Moved to :mod:`polhom_logic.domain.grid.maps`; this name keeps old imports working."""

from .grid.maps import *  # noqa: F401,F403
from .grid.maps import __all__  # noqa: F401
