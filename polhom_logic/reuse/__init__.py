"""Stage 7 — reuse: general policies as options, SMDP Q-learning, learning curves (thesis Sections 3.2 and 6.1)."""

from .options import Option, bindings, general_options, run_option, source_options
from .smdp import Curve, CurveSummary, LevelStats, SMDPResult, curve_summary, macro_table, smdp_q_learning, smdp_update

__all__ = ["Option", "bindings", "general_options", "run_option", "source_options", "Curve", "SMDPResult",
           "curve_summary", "CurveSummary", "LevelStats", "macro_table", "smdp_q_learning", "smdp_update"]
