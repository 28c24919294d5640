"""The `cohand` command line: one sub-command per module that registers itself.

Each module in `COMMAND_MODULES` exposes ``register(subparsers)``, which adds its sub-commands and
sets ``func`` on each parser to a callable ``func(args) -> int`` returning the exit code.
`COMMANDS` names the module of each command, so a run of one command imports only its module
(each pulls in a different stack: the server's settings and database, or the simulation); help
and unknown commands load them all.

`entry` is the installed ``cohand`` program and ``python -m cohand``: `main` on the process's
arguments, after starting the campaign workers' forkserver for a command that runs a local
campaign (`runs_local_campaign`), so that the workers' imports begin before this process's own.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from typing import NoReturn

from cohand import __version__

COMMAND_MODULES: tuple[str, ...] = (
    "server.commands",
    "server.rescore_command",
    "cohand.commands.simulate",
    "cohand.commands.campaign",
)

COMMANDS: dict[str, str] = {
    "serve": "server.commands",
    "user": "server.commands",
    "rescore": "server.rescore_command",
    "simulate": "cohand.commands.simulate",
    "campaign": "cohand.commands.campaign",
}
"""The module that registers each top-level command (a test checks it against the modules)."""


class _Parser(argparse.ArgumentParser):
    """Bad arguments end with one line on stderr and exit code 2 (no usage dump)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command, or of `command` alone if it is one of `COMMANDS`."""
    parser = _Parser(
        prog="cohand",
        description="Lab console for adaptive robot-to-human handovers (coefficiency study).",
    )
    parser.add_argument("--version", action="version", version=f"cohand {__version__}")
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND")
    modules = (COMMANDS[command],) if command in COMMANDS else COMMAND_MODULES
    for name in modules:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    words = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(words[0] if words else None)
    args = parser.parse_args(words)
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help()
        return 2
    try:
        return int(func(args))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


def runs_local_campaign(words: Sequence[str]) -> bool:
    """Whether a command line (without the program name) runs a campaign on a LocalCluster:
    ``simulate`` and ``campaign run`` without ``--scheduler``, unless it asks for help."""
    words = list(words)
    if {"-h", "--help"} & set(words):
        return False
    if words[:1] == ["simulate"]:
        return True
    return words[:2] == ["campaign", "run"] and not any(
        w == "--scheduler" or w.startswith("--scheduler=") for w in words
    )


def entry() -> int:
    """The ``cohand`` program: `main` on ``sys.argv``, the forkserver of a local campaign's
    workers started first (`cohand.campaign.forkserver`; about 0.35 s sooner than the command
    itself would start it). Bad arguments still end at once with their one line; the
    forkserver then ends with this process."""
    words = sys.argv[1:]
    if runs_local_campaign(words):
        from cohand.campaign.forkserver import start_forkserver

        start_forkserver()
    return main(words)
