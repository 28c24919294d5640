"""The CLI loads only the module of the command it runs, and its map of commands is complete."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from cohand import cli


def _top_level(parser: argparse.ArgumentParser) -> set[str]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return set(action.choices)
    return set()


def test_every_command_is_mapped_to_the_module_that_registers_it() -> None:
    assert _top_level(cli.build_parser()) == set(cli.COMMANDS)
    assert set(cli.COMMANDS.values()) == set(cli.COMMAND_MODULES)
    for command, module in cli.COMMANDS.items():
        parser = cli.build_parser(command)
        assert command in _top_level(parser), (command, module)


@pytest.mark.parametrize("word", [None, "--help", "no-such-command"])
def test_help_and_unknown_words_load_every_command(word: str | None) -> None:
    assert _top_level(cli.build_parser(word)) == set(cli.COMMANDS)


def test_an_unknown_command_fails_with_one_line_naming_the_choices(
    capsys: pytest.CaptureFixture[str],
) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(["no-such-command"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "invalid choice" in err[0] and "simulate" in err[0]


def test_simulate_does_not_import_the_server() -> None:
    code = (
        "import sys\n"
        "from cohand import cli\n"
        "try:\n"
        "    cli.main(['simulate', '--subjects', '0'])\n"
        "except SystemExit:\n"
        "    pass\n"
        "print(sorted(m for m in sys.modules if m == 'server' or m.startswith('server.')))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stdout + out.stderr
