"""Moved to :mod:`polhom_logic.envs.minigrid`; this name keeps old imports working."""

from .envs.minigrid import *  # noqa: F401,F403
from .envs.minigrid import __all__  # noqa: F401
