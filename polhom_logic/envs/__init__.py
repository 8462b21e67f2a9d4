"""Adapters to other environment libraries (the ``gym`` and ``minigrid`` extras): nothing in the core imports them.

* :mod:`.gymnasium_env` — the grid worlds as a Gymnasium environment (``polhom_logic/GridWorld-v0``);
* :mod:`.minigrid` — MiniGrid grids converted into map files;
* :mod:`.skill_wrapper` — a Gymnasium wrapper offering a skill's options as extra actions;
* :mod:`.minigrid_mdp` — a MiniGrid layout as a tabular MDP, and a skill's options on it.

(A Gymnasium toy-text environment becomes an MDP the other way round, with
:meth:`polhom_logic.domain.TabularMDP.from_gymnasium`.)
"""
