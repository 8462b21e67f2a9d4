"""Moved to :mod:`polhom_logic.domain.grid.bindings`; this name keeps old imports working."""

from .grid.bindings import *  # noqa: F401,F403
from .grid.bindings import __all__  # noqa: F401
