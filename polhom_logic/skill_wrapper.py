"""Moved to :mod:`polhom_logic.envs.skill_wrapper`; this name keeps old imports working."""

from .envs.skill_wrapper import *  # noqa: F401,F403
from .envs.skill_wrapper import __all__  # noqa: F401
