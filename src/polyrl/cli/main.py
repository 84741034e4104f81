"""``polyrl``: the command-line entry point.

Each subcommand lives in its own module of this package with ``add_arguments(parser)``
and ``run(args) -> int``. Bad input raises ``UsageError`` (or ``ValueError`` from a
layer's checks) before any work starts; it is printed as one line and exits with 2. A file
that cannot be written (``polyrl.atomic.WriteError``: a full disk, say) is printed as one
line naming the file and exits with 1. A run whose learning diverged (a
``FloatingPointError``: ``polyrl.training.divergence``) is one line, exit 1. Ctrl-C or
SIGTERM during a run is one line saying where it stopped and how to continue, exit 130
or 143 (``polyrl.training.interruption``). polyrl's own warnings (a run that will never
train, say) are one line each, ``polyrl COMMAND: warning: ...``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Sequence
from typing import Any

from polyrl.atomic import WriteError
from polyrl.version import __version__

# (name, module, one-line help), in the order --help lists them.
COMMANDS: tuple[tuple[str, str, str], ...] = (
    ("demo", "polyrl.cli.demo", "PolyRL against Gaussian and pink noise in the maze, reported"),
    ("chain", "polyrl.cli.chain", "walk a persistent action chain alone and draw it"),
    ("train", "polyrl.cli.train", "train a learner with an exploration strategy"),
    ("evaluate", "polyrl.cli.evaluate", "run a trained policy on its task, optionally filmed"),
    ("explore", "polyrl.cli.explore", "drive an environment with an exploration strategy alone"),
    ("envs", "polyrl.cli.envs", "list the tasks polyrl knows"),
    ("sweep", "polyrl.cli.sweep", "run a grid of training runs (local or Ray)"),
    ("benchmark", "polyrl.cli.benchmark", "run a named benchmark suite and report it"),
    ("tune", "polyrl.cli.tune", "search a strategy's or learner's settings with Optuna"),
    ("status", "polyrl.cli.status", "show the runs of a sweep and their state"),
    ("report", "polyrl.cli.report", "figures, tables and statistics from runs"),
)


class UsageError(ValueError):
    """Bad command-line input, reported without a traceback."""


class _Parser(argparse.ArgumentParser):
    """argparse's parser, its errors one line as every other refusal's: ``polyrl
    COMMAND: error: ...``, pointing to ``--help`` rather than printing the usage block."""

    def error(self, message: str) -> None:  # argparse exits with 2 as well
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Defaults shown where they say something: not for flags (``--force``, ``--no-*``),
    not where there is none (None), and not twice where the help states it already."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if action.default is None or isinstance(action.default, bool) or "default" in text:
            return text
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="polyrl",
        description="Trajectory-based exploration for continuous-control RL (PolyRL).",
        formatter_class=_HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"polyrl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name, module, help_text in COMMANDS:
        command = importlib.import_module(module)
        p = sub.add_parser(
            name,
            help=help_text,
            description=(command.__doc__ or help_text).strip(),
            formatter_class=_HelpFormatter,
        )
        command.add_arguments(p)
        p.set_defaults(_run=command.run, _parser=p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, unknown = parser.parse_known_args(argv)
    if unknown:  # the command's own parser says so, naming the command
        getattr(args, "_parser", parser).error(f"unrecognized arguments: {' '.join(unknown)}")
    try:
        with warnings.catch_warnings():  # the handler below, for this command only
            warnings.showwarning = _one_line_warning(args.command, warnings.showwarning)
            return int(args._run(args) or 0)
    except ValueError as err:  # UsageError included: refused input, nothing was written
        print(f"polyrl {args.command}: error: {err}", file=sys.stderr)
        return 2
    except WriteError as err:  # the input was fine; the disk or the folder refused a file
        print(f"polyrl {args.command}: error: {err}", file=sys.stderr)
        return 1
    except FloatingPointError as err:  # the run diverged; its status says where
        print(f"polyrl {args.command}: error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as err:  # a run's own interruption says where it stopped
        print(f"polyrl {args.command}: {str(err) or 'interrupted'}", file=sys.stderr)
        return getattr(err, "exit_code", 130)


def _one_line_warning(command: str, show_other: Any) -> Any:
    """A ``warnings.showwarning`` printing polyrl's warnings as one line (others as before)."""

    def show(message: Warning | str, category: type[Warning], *args: Any, **kwargs: Any) -> None:
        if category.__module__.startswith("polyrl."):
            print(f"polyrl {command}: warning: {message}", file=sys.stderr)
        else:
            show_other(message, category, *args, **kwargs)

    return show


if __name__ == "__main__":
    sys.exit(main())
