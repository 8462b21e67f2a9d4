"""The thesis' orientation grid worlds (Section 7.1), one domain built on :mod:`polhom_logic.domain.mdp`.

``gridmap`` (a validated map), ``maps`` (map files and the built-in worlds), ``tasks``
(primitive actions and tasks), ``world`` (:class:`GridWorld`, an :class:`~polhom_logic.domain.MDP`),
``bindings`` (the goal bindings of doors, objects, trash cans, tiles and stairways),
``generate`` (seeded generated houses). The stages after the domain read none of these
modules: they take any MDP, and what they need of a grid world (its goal bindings, its
derived observations, how to rebuild it from a policy file) the grid supplies through
the hooks of :mod:`polhom_logic.domain.registry`.
"""

from . import hooks  # noqa: F401,E402  (registers the grid's hooks with the generic stages)
