"""Moved to :mod:`polhom_logic.domain.grid.tasks`; this name keeps old imports working."""

from .grid.tasks import *  # noqa: F401,F403
from .grid.tasks import __all__  # noqa: F401
