"""The ``polhom`` argument parser: every subcommand, its flags, and the function that runs it.
"""

from __future__ import annotations

import argparse

from ..domain.grid.generate import FAMILIES
from .._parallel import BACKENDS, MAX_JOBS
from ..experiments.common import MAX_RUNS
from ..rules.formats import FORMATS
from .abstraction import (_cmd_abstract, _cmd_features, _cmd_grammar_check, _cmd_grammar_init, _cmd_inspect, _cmd_rules_export,
                          _cmd_rules_induce, _cmd_skills, _cmd_verify)
from .arguments import MAX_COUNT, OPTION_Q_INIT_HELP, Q_INIT, Q_INIT_HELP, SEED, STEPS, _float_in, _int_in, _Parser, _size_arg
from .experiments import _cmd_chores, _cmd_hierarchy, _cmd_lifelong, _cmd_plot, _cmd_report, _cmd_reuse, _cmd_run
from .worlds import _cmd_generate, _cmd_import_minigrid, _cmd_learn, _cmd_show, _cmd_worlds


def _backend_flags(s, what: str) -> None:
    """``--backend`` and ``--scheduler``: where ``what`` run (the results do not depend on it)."""
    s.add_argument("--backend", choices=list(BACKENDS), default="loky",
                   help=f"where {what} go: joblib's process pool (default), a Dask cluster, a Ray cluster")
    s.add_argument("--scheduler", metavar="ADDRESS",
                   help="the Dask scheduler or Ray cluster to connect to (default: a local one for this run)")

def _second_level_args(s, *, steps: int, skill: str) -> None:
    """The arguments ``polhom hierarchy`` and ``polhom chores`` share: output, runs, budget, seed, processes, slack."""
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--runs", type=_int_in(1, MAX_RUNS, "a number of runs"), default=30, help="learning runs per condition")
    s.add_argument("--steps", type=STEPS, default=steps, help=f"primitive steps per run (default {steps:,})")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--jobs", type=_int_in(1, MAX_JOBS, "a number of processes"), default=1)
    s.add_argument("--slack", type=_float_in(0, 1e6, "a value"), default=10.0,
                   help=f"value {skill} may give up to be chosen in the SMDP policies (reward units; a step costs 0.25)")


def build_parser() -> argparse.ArgumentParser:
    """The ``polhom`` command's argument parser (one sub-command per pipeline stage and experiment).

    Returns
    -------
    argparse.ArgumentParser

    Examples
    --------
    >>> args = build_parser().parse_args(["reuse", "skill.json", "my.map", "--goal", "2", "--out", "out"])
    >>> args.command, args.goal, args.runs
    ('reuse', 2, 30)
    """
    from .. import __version__

    p = _Parser(prog="polhom", description="Policy homomorphism with readable rules.")
    p.add_argument("--version", action="version", version=f"polhom_logic {__version__}")
    _loudness(p, False)
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("worlds", help="list the built-in worlds")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_worlds)

    s = sub.add_parser("show", help="print a world's map with its doors numbered (0-9) and its objects lettered (a-z)")
    s.add_argument("world", help="built-in world name or .map file")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_show)

    s = sub.add_parser("learn", help="learn situation-specific policies by Q-learning and write their graphs")
    s.add_argument("world", help="built-in world name, .map file, or gym:ENV-ID (a Gymnasium env with a discrete model, "
                                 "e.g. gym:Taxi-v4, gym:FrozenLake-v1)")
    s.add_argument("--task", choices=["reach_door", "reach_tile", "pick_object", "drop_object", "clean_rooms"], default="reach_door")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--goal", help="goal door: index or X,Y (default: the map's marked goal door); for gym:ENV-ID a goal "
                                  "binding NAME=VALUE[,NAME=VALUE], several separated by ';' (e.g. taxi_row=0,taxi_col=0)")
    g.add_argument("--all-doors", action="store_true", help="one policy per door")
    s.add_argument("--task2", action="store_true", help="Task 2: keep away from the goal room's other doors")
    s.add_argument("--object", type=_int_in(0, 10**6, "an object index"), help="object index for pick_object / drop_object")
    s.add_argument("--tile", type=_int_in(0, 10**6, "a goal tile index"), help="goal tile index for reach_tile (default 0)")
    s.add_argument("--all-objects", action="store_true", help="one policy per object")
    s.add_argument("--colours", help="clean_rooms: comma-separated colours to clean (default all)")
    s.add_argument("--stochastic", action="store_true", help="80/20 dynamics (thesis Section 7.1)")
    s.add_argument("--actions", help="gym:ENV-ID: keep only these actions (numbers or names, comma-separated)")
    s.add_argument("--blocked", action="store_true", help="gym:ENV-ID: add blocked_ACTION attributes (the action leaves "
                                                         "the state unchanged: walls); on FrozenLake hole_north/south/"
                                                         "east/west too (the neighbouring cell is a hole)")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--steps", type=STEPS, default=10_000_000, help="budget of primitive steps (stops early once optimal)")
    s.add_argument("--gamma", type=_float_in(0, 1, "a discount", open_lo=True, open_hi=True), default=0.99)
    s.add_argument("--jobs", type=_int_in(1, MAX_JOBS, "a number of processes"), default=1, help="processes for several policies (results do not depend on it)")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_learn)

    s = sub.add_parser("features", help="print every feature's name, expression and value at one state")
    s.add_argument("--grammar", default="door", help="shipped grammar name or .grammar file (default: door)")
    s.add_argument("--world", help="world whose states the features are fitted on (default: by grammar)")
    s.add_argument("--state", required=True, help="X,Y,O or X,Y,O,FLOOR")
    s.add_argument("--goal", required=True, help="GX,GY or GX,GY,FLOOR: the goal binding G")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_features)

    s = sub.add_parser("grammar", help="grammar tools")
    gsub = s.add_subparsers(dest="grammar_command", required=True)
    c = gsub.add_parser("check", help="report a grammar's errors, or its sorts, operators and feature count")
    c.add_argument("file", help="a .grammar file or a shipped grammar name")
    c.add_argument("--world", help="world whose states the features are counted on (default: by grammar)")
    c.add_argument("--policy", help="a policy file whose states (and goal) the features are counted on: any MDP's")
    c.add_argument("--attributes", help="only check that the grammar reads these raw attributes (comma-separated)")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=_cmd_grammar_check)
    c = gsub.add_parser("init", help="write a starting grammar over the attributes of policy files (any MDP's), to edit")
    c.add_argument("policies", nargs="+", help="policy files of one domain (their goals say which attributes a goal binds)")
    c.add_argument("--out", required=True, help="the .grammar file to write (an existing file is kept unless --replace)")
    c.add_argument("--name", default=None, help="the grammar's name (default: the file's stem)")
    c.add_argument("--replace", action="store_true", help="replace an existing --out file")
    c.set_defaults(func=_cmd_grammar_init)

    s = sub.add_parser("rules", help="rule tools")
    rsub = s.add_subparsers(dest="rules_command", required=True)
    c = rsub.add_parser("export", help="print a rules file as text, markdown, latex, python, sql, sympy or json")
    c.add_argument("file", help="a rules JSON file, or a skill file (its abstract states' rules)")
    c.add_argument("--format", default="text", choices=list(FORMATS))
    c.set_defaults(func=_cmd_rules_export)
    c = rsub.add_parser("induce", help="for each action, the rule of the states where a policy takes only that action")
    c.add_argument("policy", help="a policy JSON file (from polhom learn)")
    c.add_argument("--grammar", help="shipped grammar name or .grammar file (default: the policy's task's, e.g. door "
                                     "for REACH DOOR, object for PICK and DROP)")
    c.add_argument("--seed", type=SEED, default=0)
    c.add_argument("--dnf", action="store_true", help="write the union of the tree's rules where one conjunction is not enough")
    c.add_argument("--out", required=True, help="rules JSON file to write")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=_cmd_rules_induce)

    s = sub.add_parser("abstract", help="abstract a general policy from situation-specific policies")
    s.add_argument("policies", nargs="+", help="policy JSON files")
    s.add_argument("--grammar", help="shipped grammar name or .grammar file (default: the policies' task's, e.g. door "
                                     "for REACH DOOR, object for PICK and DROP)")
    s.add_argument("--epsilon", type=_float_in(0, 1, "an approximation bound", open_hi=True), default=0.0, help="0: partial homomorphism; > 0: approximate")
    s.add_argument("--max-states", type=_int_in(1, MAX_COUNT, "a number of abstract states"), help="stop after this many abstract states")
    s.add_argument("--score", choices=["utility", "coverage"], default="utility",
                   help="score extensions by utility gain (thesis Chapter 4 and Section 6.3, default) or by states covered "
                        "(faster; gives one general policy and no lattice, whose nodes are kept by utility)")
    s.add_argument("--trajectories", type=_int_in(1, MAX_COUNT, "a number of trajectories"), help="trajectories per policy for the utility (default: one per state)")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--out", required=True, help="skill JSON file to write")
    s.add_argument("--regions", help="also write a PNG of the covered states on each map (needs matplotlib)")
    s.add_argument("--depth", type=_int_in(0, 8, "a number of lattice levels"), default=1,
                   help="levels of maximal subsets in the generalisation lattice below the top (default 1); "
                        "each policy alone is the lowest level")
    s.add_argument("--no-lattice", dest="depth", action="store_const", const=None,
                   help="one general policy, no lattice (then --score applies)")
    s.add_argument("--allow-unconverged", action="store_true",
                   help="use policies their learner recorded as not converged (flagged in the skill)")
    s.add_argument("--jobs", type=_int_in(1, MAX_JOBS, "a number of processes"), default=1,
                   help="processes for the lattice's node searches (the lattice does not depend on it)")
    _backend_flags(s, "the lattice's node searches")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_abstract)

    s = sub.add_parser("verify", help="check a general policy against base policies (exit 1 on any violation)")
    s.add_argument("skill")
    s.add_argument("policies", nargs="+")
    s.add_argument("--epsilon", type=_float_in(0, 1, "an approximation bound", open_hi=True), help="default: the skill's own epsilon")
    s.add_argument("--allow-unconverged", action="store_true", help="check policies their learner recorded as not converged")
    s.add_argument("--transfer", action="store_true",
                   help="the policies are of other worlds (not the skill's own): report where the skill decides on "
                        "them and how often it acts as they do, instead of checking C1-C5")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_verify)

    s = sub.add_parser("inspect", help="print a general policy's abstract states (as the thesis' Table 7.1)")
    s.add_argument("skill")
    s.add_argument("--format", default="text", choices=["text", "markdown", "latex", "json"])
    s.add_argument("--trajectory", help="a policy file: follow one of its trajectories and show its abstract states")
    s.add_argument("--start", help="the trajectory's start: X,Y,O[,FLOOR] in a grid world (default 6,5,0), or "
                                   "NAME=VALUE[,...] of any MDP's attributes (default: its first start state)")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--node", help="the abstract states of one lattice node (e.g. n3) as a general policy of its own")
    s.set_defaults(func=_cmd_inspect)

    s = sub.add_parser("import-minigrid", help="convert a MiniGrid env's grid (after reset with --seed) into a .map file")
    s.add_argument("env_id", metavar="ENV-ID", help="e.g. MiniGrid-MultiRoom-N4-S5-v1")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--out", required=True, help="the .map file to write")
    s.set_defaults(func=_cmd_import_minigrid)

    s = sub.add_parser("generate", help="write a seeded random world (rooms joined by doors) as a .map file")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--rooms", type=_int_in(1, 1000, "a number of rooms"), help="rooms per floor (default 4)")
    s.add_argument("--size", type=_size_arg, help="WIDTHxHEIGHT of each floor, walls included (default 17x17)")
    s.add_argument("--floors", type=_int_in(1, 8, "a number of floors"), help="floors joined by stairways (default 1)")
    s.add_argument("--objects", type=_int_in(0, 1000, "a number of objects"), help="objects to place (default 0)")
    s.add_argument("--trash", type=_int_in(0, 100, "a number of trash cans"), help="trash cans to place (default 0)")
    s.add_argument("--obstacles", type=_float_in(0, 0.5, "a share of cells", open_hi=True),
                   help="share of room cells that become obstacles (default 0)")
    s.add_argument("--tiles", type=_int_in(0, 100, "a number of goal tiles"), help="goal tiles (*) to place (default 0)")
    s.add_argument("--family", choices=sorted(FAMILIES), help="draw every parameter from a family instead")
    s.add_argument("--out", required=True, help="the .map file to write")
    s.set_defaults(func=_cmd_generate)

    s = sub.add_parser("lifelong", help="the lifelong agent: a curriculum of tasks, a skill store that grows and prunes itself")
    s.add_argument("curriculum", metavar="CURRICULUM", help="a curriculum .toml file, or a shipped one: 'default', 'household', 'tower' or 'tower_floors'")
    s.add_argument("--store", required=True, help="the skill store's folder (made if missing)")
    s.add_argument("--out", required=True, help="output folder; rerun the same command to resume a stopped run")
    s.add_argument("--world-shift", type=SEED, default=0, help="added to every generated world's seed")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_lifelong)

    s = sub.add_parser("hierarchy", help="skills over skills: abstract a second-level REACH DOOR skill over door skills "
                                         "in generated houses and measure its reuse in unseen ones")
    _second_level_args(s, steps=150_000, skill="a door skill")
    s.add_argument("--first-skill", help="a first-level REACH DOOR skill file (default: abstracted from E1 and four generated worlds)")
    s.add_argument("--no-progress", action="store_true")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_hierarchy)

    s = sub.add_parser("chores", help="skills over skills: abstract a second-level CLEAN ROOMS skill over door, stairway, "
                                      "PICK and DROP skills in two-floor houses and measure its reuse in unseen three-floor ones")
    _second_level_args(s, steps=4_000_000, skill="a skill")
    s.add_argument("--first-skills", metavar="DIR",
                   help="a folder with the first-level skill files reach_door.json, climb.json, pick_object.json, "
                        "drop_object.json (e.g. an earlier run's first/; default: abstracted here)")
    s.add_argument("--no-progress", action="store_true")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_chores)

    s = sub.add_parser("reuse", help="learn a door of your own map with a stored skill as options, against primitive actions only")
    s.add_argument("skill", help="a skill JSON file (from polhom abstract or polhom run), or with --store a stored skill's name")
    s.add_argument("--store", help="a skill store (polhom skills): SKILL names one of its skills")
    s.add_argument("map", help="a .map file or a built-in world name; or a policy file (.json) of any MDP, whose task is learned")
    s.add_argument("--goal", type=_int_in(0, 255, "a door number"), help="the door to reach (default: the map's goal door, else 0)")
    s.add_argument("--goals", help="with a policy file: more goal bindings to offer options for, NAME=VALUE[,...] "
                                   "separated by ';' (default: the task's own goal only)")
    s.add_argument("--stochastic", action="store_true", help="the 80/20 dynamics")
    s.add_argument("--runs", type=_int_in(1, MAX_RUNS, "a number of runs"), default=30)
    s.add_argument("--steps", type=STEPS, help="primitive steps per run (default 150,000; 400,000 stochastic)")
    s.add_argument("--q-init", type=Q_INIT, default=0.0, help=Q_INIT_HELP)
    s.add_argument("--option-q-init", type=Q_INIT, help=OPTION_Q_INIT_HELP)
    s.add_argument("--start", choices=["any", "top"], default="any",
                   help="where an option may start: wherever the skill decides (default), or, for a lattice, only where "
                        "its top node does, going on by every node")
    s.add_argument("--seed", type=SEED, default=0)
    s.add_argument("--jobs", type=_int_in(1, MAX_JOBS, "a number of processes"), default=1)
    s.add_argument("--conditions", help="comma-separated, of primitive, general (an option per door), general_bound "
                   "(the goal door's option only); default all three")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--no-progress", action="store_true")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_reuse)

    s = sub.add_parser("skills", help="the skills and concepts memory: a store of general policies")
    ksub = s.add_subparsers(dest="skills_command", required=True)
    for cmd, helptext in (("list", "the stored skills"), ("show", "one skill's abstract states"),
                          ("add", "store a skill file (creates the store)"), ("remove", "forget a skill"),
                          ("concepts", "the features the stored rules use, and where"),
                          ("check", "report (and with --repair delete) orphan and temporary files; exit 1 on missing or altered skills"),
                          ("choose", "choose the options for a new task by incremental utility over a history of tasks")):
        c = ksub.add_parser(cmd, help=helptext)
        c.add_argument("store", help="the store's folder")
        if cmd == "add":
            c.add_argument("skill", help="a skill JSON file (from polhom abstract)")
            c.add_argument("--name", help="name in the store (default: the file's stem)")
            c.add_argument("--replace", action="store_true")
        if cmd in ("show", "remove"):
            c.add_argument("name")
        if cmd == "check":
            c.add_argument("--repair", action="store_true", help="delete orphan and temporary files")
        if cmd == "choose":
            c.add_argument("policies", nargs="+", help="policy files of the tasks met so far")
            c.add_argument("--trajectories", type=_int_in(1, MAX_COUNT, "a number of trajectories"), default=1000, help="trajectories sampled per task")
            c.add_argument("--seed", type=SEED, default=0)
            c.add_argument("--boost", type=_float_in(1, 1000, "an exploration weight"), default=2.0, help="exploration weight of the best option")
        c.add_argument("--json", action="store_true")
        c.set_defaults(func=_cmd_skills)

    s = sub.add_parser("run", help="run one of the thesis' experiments (thesis Chapter 7) into an output folder")
    s.add_argument("experiment", nargs="?", choices=["E1", "E2", "E3", "E4", "E5", "E6"], type=str.upper,
                   help="E1/E2: REACH DOOR reused in novel worlds (deterministic/stochastic); E3: clean rooms with "
                        "REACH DOOR; E4/E5: task types (deterministic/stochastic); E6: clean rooms on two floors")
    s.add_argument("--out", required=True, help="output folder; rerun the same command to resume a stopped run "
                                                "(its finished learning runs are kept in OUT/.runs)")
    s.add_argument("--config", metavar="FILE.toml", help="the experiment and its settings from a TOML file "
                   "(worlds, grammar, epsilon, budgets, conditions, runs; see docs/reuse.md); flags given here win")
    s.add_argument("--runs", type=_int_in(1, MAX_RUNS, "a number of runs"), help="learning runs per condition (E1-E3, E6; default 30)")
    s.add_argument("--steps", type=STEPS, help="primitive steps per learning run (default: per experiment)")
    s.add_argument("--q-init", type=Q_INIT, help=Q_INIT_HELP + " (E1-E3, E6)")
    s.add_argument("--option-q-init", type=Q_INIT, help=OPTION_Q_INIT_HELP + " (E1-E3, E6)")
    s.add_argument("--option-start", choices=["any", "top"],
                   help="E3/E6: 'any' (default): each skill one general policy, its options started wherever its rules "
                        "hold; 'top': each skill the safe lattice, its options started where its top node decides and "
                        "run by every node (with --option-q-init -25 E3's and E6's offered setting, docs/decisions.md)")
    s.add_argument("--learner", choices=["strong", "thesis"],
                   help="E3/E6: every condition's learner: 'strong' (default; model backups, planning sweeps) or "
                        "'thesis' (sampled SMDP Q-learning, 1/(1+visits) rate, Boltzmann exploration, no planning)")
    s.add_argument("--seed", type=SEED, help="default 0")
    s.add_argument("--jobs", type=_int_in(1, MAX_JOBS, "a number of processes"), default=1, help="processes (results do not depend on it)")
    _backend_flags(s, "the runs")
    s.add_argument("--source", choices=["learned", "optimal"],
                   help="base policies by Q-learning (default) or value iteration")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_run)

    s = sub.add_parser("plot", help="learning curves of one task from curves_*.npz files (runs, seeds, conditions): "
                                    "a table of steps to 90%% / 99%% of optimal, and a plot")
    s.add_argument("curves", nargs="+", metavar="CURVES.npz", help="curve files of polhom run / reuse (one task)")
    s.add_argument("--out", help="the PNG to write (needs matplotlib); default: the table only")
    s.add_argument("--title")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=_cmd_plot)

    s = sub.add_parser("report", help="one self-contained report.html of an output folder of run, reuse, lifelong, "
                                      "hierarchy or chores: tables, curves, the lattice with its rules, the command")
    s.add_argument("folder", metavar="FOLDER", help="the output folder (it holds results.json)")
    s.add_argument("--out", help="the HTML file to write (default FOLDER/report.html)")
    s.set_defaults(func=_cmd_report)
    _loudness_everywhere(p)
    return p


def _loudness(parser, default) -> None:
    loud = parser.add_mutually_exclusive_group()
    loud.add_argument("-v", "--verbose", action="store_true", default=default,
                      help="report each stage's progress on stderr")
    loud.add_argument("-q", "--quiet", action="store_true", default=default,
                      help="no progress bars, and only errors on stderr")


def _loudness_everywhere(root) -> None:
    """``-v``/``-q`` before the sub-command or after it (a sub-command's default leaves the root's value alone)."""
    todo = [root]
    while todo:
        p = todo.pop()
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sp in dict.fromkeys(action.choices.values()):
                    if not any(isinstance(a, argparse._SubParsersAction) for a in sp._actions):
                        _loudness(sp, argparse.SUPPRESS)
                    todo.append(sp)
