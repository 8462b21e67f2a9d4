"""A map of your own and a grammar of your own: features, then a rule.

Writes nothing; everything is built from text in this file.

    python examples/own_map_own_grammar.py
"""

from __future__ import annotations

from polhom_logic.domain import GridWorld, ReachDoor, parse_map
from polhom_logic.features import FeatureSpace, observations, parse_grammar
from polhom_logic.learning import value_iteration
from polhom_logic.domain import goal_binding
from polhom_logic.policy import policy_graph, policy_matrix
from polhom_logic.rules import RuleInducer

MAP = """
name: l_room
title: An L-shaped room with one door
floor 0:
##########
#........#
#........#
#...######
#...######
#...D#####
##########
"""

GRAMMAR = """
grammar mine "distance ahead and sideways to the goal, and the wall in front"
sort num : number
sort bool : boolean
sort vec : vector
attribute A  : vec  = x, y
attribute F  : vec  = fx, fy
attribute G  : vec  = goal_x, goal_y
attribute BF : bool = blocked_front
operator vsub(vec, vec) -> vec   text "($0 − $1)"
operator dot(vec, vec) -> num    commutative text "$0·$1"
operator cross(vec, vec) -> num  text "$0×$1"
operator gt(num, num) -> bool    text "$0 > $1"
rule Num  : num  = dot(vsub(G, A), F) | cross(F, vsub(G, A))
rule Bool : bool = gt(Num, 0) | BF
features Num, Bool
name AHEAD = dot(vsub(G, A), F)   "how far the goal is ahead"
name RIGHT = cross(F, vsub(G, A)) "how far the goal is to the right"
"""


def main() -> None:
    world = GridWorld(parse_map(MAP, source="l_room.map"), ReachDoor(goal=0))
    grammar = parse_grammar(GRAMMAR, source="mine.grammar")
    obs = observations(world.attributes, goal_binding(world))
    space = FeatureSpace(grammar).fit(obs)
    print(f"{world}; grammar {grammar.name}: {', '.join(space.names_)}")
    X = space.transform(obs)
    pi = policy_matrix(policy_graph(world, value_iteration(world)[1]))
    live = ~world.goal_mask
    y = pi[live, 0] == 1.0          # FORWARD is the only optimal action
    rule = RuleInducer().fit(X[live], y, features=space.features_).rules_[0]
    print(f"FORWARD, first rule found: {rule}")


if __name__ == "__main__":
    main()
