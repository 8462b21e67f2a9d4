"""Moved to :mod:`polhom_logic.envs.gymnasium_env`; this name keeps old imports working."""

from .envs.gymnasium_env import *  # noqa: F401,F403
from .envs.gymnasium_env import __all__  # noqa: F401
