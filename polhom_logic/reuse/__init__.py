"""Stage 7 — reuse: general policies as options, SMDP Q-learning, learning curves, skills over skills (thesis Sections 3.2 and 6.1, Chapter 8)."""

from .options import (ChainOption, Option, bindings, general_options, option_lengths, random_options, run_option,
                      shortest_path_option, source_options)
from .curves import (Curve, CurveSummary, LevelStats, curve_summary, level_stats, load_curves, never_finishing_return,
                     save_curves, summarise_conditions, compare_levels)
from .evaluation import (bootstrap_band, bootstrap_interval, censored_times, compare_times, evaluation_schedule, interquartile_mean,
                         kaplan_meier_median, performance_profile, ratio_bound)
from .macro import chain_return, macro_table
from .smdp import SMDPResult, smdp_q_learning, smdp_update
from .hierarchy import Roles, option_roles, own_door_options, skill_options, smdp_policy_graph, smdp_values

__all__ = ["Option", "ChainOption", "bindings", "general_options", "run_option", "shortest_path_option", "source_options",
           "random_options", "option_lengths",
           "Curve", "SMDPResult",
           "curve_summary", "CurveSummary", "LevelStats", "level_stats", "never_finishing_return", "save_curves", "load_curves",
           "summarise_conditions", "compare_levels", "evaluation_schedule", "censored_times", "bootstrap_interval", "bootstrap_band", "compare_times",
           "kaplan_meier_median", "interquartile_mean", "performance_profile", "ratio_bound", "macro_table", "chain_return", "smdp_q_learning", "smdp_update",
           "Roles", "option_roles", "own_door_options", "skill_options", "smdp_policy_graph", "smdp_values"]
