"""The ``polhom`` command line.

The parser is in :mod:`~polhom_logic.cli.parser`, argument types in :mod:`~polhom_logic.cli.arguments`, and the commands in
:mod:`~polhom_logic.cli.worlds` (worlds, learning), :mod:`~polhom_logic.cli.abstraction` (features, rules, general policies,
the store) and :mod:`~polhom_logic.cli.experiments`; this module runs them.

Every subcommand prints a readable report, or JSON with ``--json``. Errors of the
library (:class:`~polhom_logic.exceptions.PolhomError`) are printed as one line
``polhom: error: ...`` with exit status 2, never as a traceback.
"""

from __future__ import annotations

import gc
import logging
import os
import re
import shlex
import sys

from ..exceptions import PolhomError
from .parser import build_parser

__all__ = ["main", "build_parser"]


class _StderrHandler(logging.StreamHandler):
    """Writes to whatever ``sys.stderr`` is when a record comes (not the stream of the first call)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


# library parameters that library messages name ("pass allow_unconverged=True", "epsilon=0.2"), as the CLI's flags
FLAGS = {"allow_unconverged": "--allow-unconverged", "replace": "--replace", "epsilon": "--epsilon",
         "trajectories": "--trajectories", "max_states": "--max-states", "grammar": "--grammar", "seed": "--seed",
         "goal": "--goal", "all_doors": "--all-doors", "all_objects": "--all-objects", "tile": "--tile",
         "obj": "--object", "colours": "--colours", "task": "--task", "world": "--world"}

# library messages that begin "world: ..." are about a world the code built, not a --world the user gave
_NOT_LEADING = {"world"}


def cli_words(text: str) -> str:
    """A library message as the CLI says it: its Python keyword arguments become the flags that set them.

    Examples
    --------
    >>> cli_words("learn it longer, or pass allow_unconverged=True to use it anyway")
    'learn it longer, or give --allow-unconverged to use it anyway'
    >>> cli_words("an exact homomorphism (epsilon=0); try epsilon=0.2; reached max_states = 3")
    'an exact homomorphism (--epsilon 0); try --epsilon 0.2; reached --max-states 3'
    >>> cli_words("goal: world 'w' marks no goal door; pass goal=DOOR or all_doors=True, or task='reach_tile'")
    "--goal: world 'w' marks no goal door; give --goal DOOR or --all-doors, or --task reach_tile"
    """
    def switch(m):
        return f"give {FLAGS[m[1]]}" if m[1] in FLAGS else m[0]

    def value(m):
        word = m[2][1:-1] if re.fullmatch(r"'[\w.-]+'", m[2]) else m[2]     # a quoted plain word, as a shell takes it
        return f"{FLAGS[m[1]]} {word}" if m[1] in FLAGS else m[0]

    def leading(m):                   # "goal: ..." names the parameter the message is about
        return f"{FLAGS[m[1]]}:" if m[1] in FLAGS and m[1] not in _NOT_LEADING else m[0]

    def give(m):                      # "pass goal=DOOR": the CLI's user gives a flag
        return "give " if m[1] in FLAGS else m[0]

    def on(m):                        # "or all_doors=True"
        return FLAGS[m[1]] if m[1] in FLAGS else m[0]

    text = re.sub(r"^([a-z_]+):(?= )", leading, text)
    text = re.sub(r"\bpass ([a-z_]+)=True\b", switch, text)
    text = re.sub(r"\bpass (?=([a-z_]+)=)", give, text)
    text = re.sub(r"(?<![\w.-])([a-z_]+)=True\b", on, text)
    return re.sub(r"(?<![\w.-])([a-z_]+) ?= ?(-?[0-9][0-9.]*|'[^']*'|[A-Z][A-Z_]*\b)", value, text)


class _CliFormatter(logging.Formatter):
    def format(self, record):
        return cli_words(super().format(record))


def _configure_logging(args) -> None:
    """The library logs through ``polhom_logic.*`` loggers; the CLI shows them on stderr (warnings by default)."""
    level = logging.INFO if args.verbose else logging.ERROR if args.quiet else logging.WARNING
    logger = logging.getLogger("polhom_logic")
    logger.setLevel(level)
    if not any(isinstance(h, _StderrHandler) for h in logger.handlers):
        handler = _StderrHandler()
        handler.setFormatter(_CliFormatter("polhom: %(message)s"))
        logger.addHandler(handler)
    if args.quiet and hasattr(args, "no_progress"):
        args.no_progress = True


def _one_line(exc: BaseException) -> str:
    text = cli_words(str(exc))
    return text if "\n" not in text and "\r" not in text else " ".join(text.split())


#: The commands whose ``--out`` is a folder of results (``polhom report`` reads it).
_FOLDER_COMMANDS = ("run", "reuse", "lifelong", "hierarchy", "chores")


def _record_command(args, argv, status) -> None:
    """Write the command line into a results folder a command just filled (``command.txt``, for ``polhom report``)."""
    from .._io import atomic_write_text
    from ..report import COMMAND_FILE
    out = getattr(args, "out", None)
    if status != 0 or args.command not in _FOLDER_COMMANDS or out is None or not os.path.isdir(out):
        return
    atomic_write_text(os.path.join(out, COMMAND_FILE), "polhom " + shlex.join(str(a) for a in argv) + "\n")


def main(argv: list[str] | None = None) -> int:
    """Run the ``polhom`` command; bad input ends with a one-line error naming what was wrong.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 on success, 1 when a check fails (``verify``, ``skills check``),
        2 on bad input.

    Examples
    --------
    >>> main(["worlds"]) == 0  # doctest: +ELLIPSIS
    e1_four_rooms ...
    True
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:       # --help, --version, or a bad argument (reported on one line)
        return int(exc.code or 0)
    if args.verbose and args.quiet:
        print("polhom: error: -v/--verbose, -q/--quiet: give one of them, not both", file=sys.stderr)
        return 2
    _configure_logging(args)
    try:
        status = args.func(args)
        _record_command(args, sys.argv[1:] if argv is None else argv, status)
        return status
    except PolhomError as exc:
        print(f"polhom: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:           # output piped into head & co. (before OSError, its base class)
        try:                          # nothing more reaches the pipe; quiet the flush at exit
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 0
    except OSError as exc:            # the file system said no: name the file, never a traceback
        where = exc.filename if exc.filename is not None else ""
        print(f"polhom: error: {where}{': ' if where else ''}{exc.strerror or exc}", file=sys.stderr)
        return 2


def console_main() -> int:
    """The ``polhom`` executable: :func:`main`, then an exit that does not collect what the command left behind.

    A process that has imported the abstraction's libraries and run an experiment spends
    about a second collecting its millions of objects at exit (after its last line of
    output); ``gc.freeze()`` leaves them to the operating system. Only here, where the
    process ends next: a program that calls :func:`main` keeps collecting as usual.

    Returns
    -------
    int
        :func:`main`'s exit status.
    """
    status = main()
    gc.freeze()
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(console_main())
