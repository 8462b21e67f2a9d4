"""Argument types of the ``polhom`` command: bounded numbers, seeds, doors, sizes, paths inside an output folder.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

from ..exceptions import TaskError

MAX_STEPS = 10**10          # primitive steps of one learning run


MAX_SEED = 2**32 - 1


MAX_COUNT = 10**6           # trajectories, abstract states


def _int_in(lo: int, hi: int, what: str):
    """An argparse type: an integer from ``lo`` to ``hi`` (argparse names the flag in its error)."""
    def parse(text: str) -> int:
        try:
            v = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what} (an integer from {lo:,} to {hi:,}), got {text!r:.40}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"expected {what} (an integer from {lo:,} to {hi:,}), got {v:,}")
        return v
    return parse


def _float_in(lo: float, hi: float, what: str, *, open_lo=False, open_hi=False):
    """An argparse type: a finite number in the interval (the ends open or closed)."""
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = float("nan")
        ok = math.isfinite(v) and (v > lo if open_lo else v >= lo) and (v < hi if open_hi else v <= hi)
        if not ok:
            interval = f"{'(' if open_lo else '['}{lo}, {hi}{')' if open_hi else ']'}"
            raise argparse.ArgumentTypeError(f"expected {what} in {interval}, got {text!r:.40}")
        return v
    return parse


class _Parser(argparse.ArgumentParser):
    """argparse, with its errors as one line (``polhom CMD: error: ...``, exit status 2) and no usage dump.

    A flag the command does not know is reported before a missing required one (argparse
    checks the required ones first, so ``learn W --bogus`` would ask for ``--out``).
    """

    _argv: list[str] = []

    def parse_known_args(self, args=None, namespace=None):
        if self.prog == "polhom":               # the root: remember what the sub-commands are parsing
            _Parser._argv = list(sys.argv[1:] if args is None else args)
        return super().parse_known_args(args, namespace)

    def error(self, message: str):
        if message.startswith("the following arguments are required"):
            unknown = self._unknown_flags()
            if unknown:
                message = f"unrecognized arguments: {' '.join(unknown)}"
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")

    def _unknown_flags(self) -> list[str]:
        """The tokens after this (sub-)command's name that look like flags it does not have."""
        argv, words = _Parser._argv, self.prog.split()[1:]
        i = 0
        for w in words:                          # skip to just after this command's own name
            while i < len(argv) and argv[i] != w:
                i += 1
            i += 1
        known = self._option_string_actions
        return [t for t in argv[i:] if t.startswith("-") and t != "--" and not re.fullmatch(r"-\d[\d.e-]*", t)
                and t.split("=", 1)[0] not in known]


SEED = _int_in(0, MAX_SEED, "a seed")


STEPS = _int_in(1, MAX_STEPS, "a number of steps")


#: every condition's initial action value (0 by default; -25, the floor of these rewards, is no optimism)
Q_INIT = _float_in(-1e6, 1e6, "an initial action value")


Q_INIT_HELP = "every condition's initial action value (default 0; -25, the return of never finishing, explores without optimism)"
OPTION_Q_INIT_HELP = ("the options' initial action value (default: --q-init's; -25, the floor, makes an option cost no "
                      "exploration: it is tried only by exploration draws)")


def _door_arg(text: str) -> int | tuple[int, ...]:
    """``--goal`` of a door: its index, or its cell ``X,Y`` / ``X,Y,FLOOR`` (the map looks it up)."""
    try:
        nums = tuple(int(p) for p in text.split(","))
    except ValueError:
        nums = ()
    if len(nums) not in (1, 2, 3):
        raise TaskError(f"--goal: expected a door index or X,Y, got {text!r}")
    return nums[0] if len(nums) == 1 else nums


def _inside(folder: Path, name: str, flag: str) -> Path:
    """``folder / name``, refused unless it is a plain file name inside ``folder`` (no separators, no '..')."""
    if not name or name != Path(name).name or name in (".", "..") or "\\" in name or "\0" in name:
        raise TaskError(f"{flag}: the output file name {name!r} would leave {str(folder)!r}")
    return folder / name


def _ints(text: str, what: str, n: tuple[int, ...]) -> list[int]:
    try:
        vals = [int(v) for v in text.split(",")]
    except ValueError:
        vals = []
    if len(vals) not in n:
        forms = " or ".join(("X,Y", "X,Y,O", "X,Y,O,FLOOR")[k - 2] for k in n)
        raise TaskError(f"{what}: expected {forms}, got {text!r}")
    return vals


def _size_arg(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d{1,4})\s*[x×X]\s*(\d{1,4})\s*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT (e.g. 17x17), got {text!r}")
    return int(m.group(1)), int(m.group(2))
