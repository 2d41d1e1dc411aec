"""``rmdijkstra``: the command-line entry point.

Errors the user can cause print one line to stderr and exit with status 2;
no traceback is shown.

What a command needs is imported when it runs: only the module of the command the command line names is
imported and its parser built in full (the others are listed by their one-line help, from
:mod:`.commands`), so ``rmdijkstra --help`` imports no numpy, no planner, no matplotlib and no raster
reader.
"""

from __future__ import annotations

import argparse
import sys
import warnings

from ..errors import Interrupted, NoPathError, RMDijkstraError, Terminated
from .commands import HELP, VALUE_OPTIONS
from .interrupts import sigterm_raises

__all__ = ["main", "OneLineParser"]

# The status of a command whose output pipe was closed: 128 + SIGPIPE, as the shell reports it.
_BROKEN_PIPE = 141

# The commands, in their order in --help.
_COMMANDS = tuple(HELP)


class _Version(argparse.Action):
    """``--version``: the installed version, read only when asked for (:mod:`importlib.metadata` is not free)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from .._version import __version__

        print(f"rmdijkstra {__version__}")  # on stdout, as argparse's own version action prints it
        parser.exit()


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr (exit status 2)."""

    def error(self, message: str):
        """Exit with status 2 and ``message`` on one line of stderr."""
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _join_negative_values(argv: list[str], value_options: set[str]) -> list[str]:
    """Turn ``--start -0.5,2`` into ``--start=-0.5,2`` so argparse reads it as a value.

    argparse takes a token that starts with '-' for an option unless it is a
    plain negative number; coordinate lists such as '-1,11,-1,11' and
    expressions such as '-x**2' are values as users type them.
    """
    joined: list[str] = []
    tokens = iter(argv)
    for token in tokens:
        if token in value_options:
            value = next(tokens, None)
            if value is not None and value.startswith("-") and not value.startswith("--") and value != "-h":
                joined.append(f"{token}={value}")
                continue
            joined.append(token)
            if value is not None:
                joined.append(value)
            continue
        joined.append(token)
    return joined


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    """Show a warning as one line on stderr, without the source line."""
    print(f"rmdijkstra: warning: {message}", file=sys.stderr)


def build_parser(command: str | None = None) -> OneLineParser:
    """The argument parser of the ``rmdijkstra`` command.

    Parameters
    ----------
    command : str, optional
        The command the command line names: its parser is built in full, every other one as its name and
        one-line help (what ``rmdijkstra --help`` lists). None builds every command in full.
    """
    parser = OneLineParser(
        prog="rmdijkstra",
        description="Shortest paths on surfaces: the RM-Dijkstra planner and its baselines.",
        epilog="Run 'rmdijkstra COMMAND --help' for a command's options. "
        "Exit status: 0 on success, 1 when no path exists, 2 for bad input, 130 when interrupted (Ctrl-C), "
        "143 when terminated (SIGTERM); what had finished is printed or kept first.",
    )
    parser.add_argument("--version", action=_Version, help="show program's version number and exit")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=OneLineParser)
    for name in _COMMANDS:
        if command is None or name == command:
            _module(name).add_parser(subparsers)
        else:
            subparsers.add_parser(name, help=HELP[name])
    return parser


def _module(command: str):
    """The module of ``command`` (its ``add_parser(subparsers)`` and ``run(args)``), imported now."""
    if command == "plan":
        from . import plan

        return plan
    if command == "field":
        from . import field

        return field
    from . import reproduce

    return reproduce


def _command(argv: list[str]) -> str:
    """The command ``argv`` names: its first token that is not an option ('' when there is none)."""
    return next((token for token in argv if not token.startswith("-")), "")


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command(argv))
    value_options = set().union(*VALUE_OPTIONS.values())
    args = parser.parse_args(_join_negative_values(argv, value_options))
    if args.command is None:
        parser.error(f"give a command: {', '.join(_COMMANDS)}")
    from threadpoolctl import threadpool_limits  # once a command runs: --help and a bad flag have exited above

    received = {"sigterm": False}
    try:
        # The command owns its process, so it may set process-wide state that the library never
        # touches: warnings shown as one line, BLAS on one thread, and SIGTERM as an exception. The
        # geodesic's dense solves are small; with BLAS threads on a 2-core machine they only contend.
        with warnings.catch_warnings(), threadpool_limits(limits=1, user_api="blas"), sigterm_raises() as received:
            warnings.showwarning = _one_line_warning
            # A surface too steep to measure overflows in numpy first; the SurfaceError that follows says it all.
            warnings.filterwarnings("ignore", message="overflow encountered", category=RuntimeWarning)
            return _module(args.command).run(args)
    except BaseException as error:  # noqa: BLE001 - each kind gets its status; anything else is re-raised
        return _failed(args.command, error, received["sigterm"])


def _failed(command: str, error: BaseException, terminated: bool) -> int:
    """The exit status for a command that raised ``error``, its one line said; a bug is raised again."""
    if terminated and isinstance(error, Exception):
        # A SIGTERM to the whole group can end a pool's workers first: the pool's failure may surface
        # before the signal's own exception. Either way the run was terminated (and what it kept is said).
        kept, error = getattr(error, "kept", None), Terminated()
        error.kept = kept  # type: ignore[attr-defined]  # what the run kept, said on its last line
    if isinstance(error, BrokenPipeError):
        # The reader went away (``rmdijkstra plan ... | head``): nothing more to say, and nowhere to say it.
        sys.stdout = None
        return _BROKEN_PIPE
    if isinstance(error, NoPathError):
        print(f"rmdijkstra {command}: {error}", file=sys.stderr)
        return 1
    if isinstance(error, KeyboardInterrupt):  # Ctrl-C, or SIGTERM as Terminated: say what was kept
        kind = type(error) if isinstance(error, Interrupted) else Interrupted
        kept = getattr(error, "kept", None) or "nothing had finished, and nothing was written"
        print(f"rmdijkstra {command}: {kind.verb}; {kept}", file=sys.stderr)
        return 128 + kind.signum
    # Bad input is an RMDijkstraError; a file system refusal (disk full, permissions) an OSError. Anything
    # else is a bug and keeps its traceback.
    if isinstance(error, (RMDijkstraError, OSError)):
        print(f"rmdijkstra {command}: error: {error}", file=sys.stderr)
        return 2
    raise error


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
