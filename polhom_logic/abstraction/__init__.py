"""Stage 5 — abstraction: the constraint search for maximal goal-based homomorphic subgraphs, and its verifier (thesis Chapter 4 and Section 6.3)."""

from .base import BasePolicy, prepare
from .general import AbstractState, GeneralPolicy, PolicyMapping
from .skillfile import load_skill, save_skill, skill_from_json, skill_to_json
from .scoring import Candidate, Choice, CoverageScore, Scorer, check_scorer
from .search import SearchResult, abstract_policies, continue_search
from .lattice import LatticeResult, build_lattice
from .verify import VerificationReport, Violation, is_homomorphic, transfer_agreement, verify_homomorphism

__all__ = ["BasePolicy", "prepare", "AbstractState", "GeneralPolicy", "PolicyMapping", "load_skill", "save_skill",
           "skill_from_json", "skill_to_json", "SearchResult", "abstract_policies", "continue_search", "Scorer", "CoverageScore", "Candidate", "Choice", "check_scorer", "VerificationReport", "Violation",
           "is_homomorphic", "verify_homomorphism", "transfer_agreement", "LatticeResult", "build_lattice"]
