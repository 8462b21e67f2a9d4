"""Collection of the doctests: modules of optional extras are skipped when the extra is not installed."""

collect_ignore = []
try:
    import gymnasium  # noqa: F401
except ImportError:
    collect_ignore += ["polhom_logic/gymnasium_env.py", "docs/gymnasium.md", "polhom_logic/skill_wrapper.py",
                       "polhom_logic/envs/gymnasium_env.py", "polhom_logic/envs/skill_wrapper.py", "docs/own_mdp.md",
                       "polhom_logic/envs/minigrid_mdp.py"]
try:
    import minigrid  # noqa: F401
except ImportError:
    collect_ignore += ["polhom_logic/minigrid.py", "docs/minigrid.md", "polhom_logic/skill_wrapper.py",
                       "polhom_logic/envs/minigrid.py", "polhom_logic/envs/skill_wrapper.py", "polhom_logic/envs/minigrid_mdp.py"]
