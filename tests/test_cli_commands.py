"""The CLI loads only the module of the command it runs, and its map of commands is complete."""

from __future__ import annotations

import argparse
import json
import os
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


@pytest.mark.parametrize(
    ("words", "local"),
    [
        (["simulate"], True),
        (["simulate", "--subjects", "3", "--out", "x"], True),
        (["campaign", "run", "spec.toml", "--out", "d"], True),
        (["campaign", "run", "spec.toml", "--scheduler", "tcp://h:8786"], False),
        (["campaign", "run", "spec.toml", "--scheduler=tcp://h:8786"], False),
        (["campaign", "report", "d"], False),
        (["simulate", "--help"], False),
        (["campaign", "run", "-h"], False),
        (["serve"], False),
        ([], False),
    ],
)
def test_which_command_lines_run_a_local_campaign(words: list[str], local: bool) -> None:
    assert cli.runs_local_campaign(words) is local


def test_the_program_starts_the_forkserver_before_a_local_campaign_only(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from cohand.campaign import forkserver

    events: list[str] = []
    monkeypatch.setattr(forkserver, "start_forkserver", lambda: events.append("fork") or True)
    monkeypatch.setattr(cli, "main", lambda words: events.append(" ".join(words)) or 0)
    for argv in (["simulate", "--subjects", "2"], ["campaign", "report", "d"]):
        monkeypatch.setattr(sys, "argv", ["cohand", *argv])
        assert cli.entry() == 0
    assert events == ["fork", "simulate --subjects 2", "campaign report d"]


@pytest.mark.parametrize(("before", "after"), [(None, "disable"), ("egl", "egl")])
def test_the_campaign_workers_load_no_opengl_unless_asked(
    monkeypatch: pytest.MonkeyPatch, before: str | None, after: str
) -> None:
    from cohand.campaign import forkserver

    if before is None:
        monkeypatch.delenv("MUJOCO_GL", raising=False)
    else:
        monkeypatch.setenv("MUJOCO_GL", before)
    forkserver.no_opengl()
    assert os.environ["MUJOCO_GL"] == after
    code = "import sys, mujoco; print('glfw' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    if after == "disable":  # MuJoCo's own switch: its import then skips GLFW
        assert out.stdout.strip().splitlines()[-1] == "False"


def test_the_forkserver_module_imports_only_the_standard_library() -> None:
    code = (
        "import json, sys\n"
        "import cohand.campaign.forkserver\n"
        "print(json.dumps(sorted(m.split('.')[0] for m in sys.modules)))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    loaded = set(json.loads(out.stdout.strip().splitlines()[-1]))
    assert not loaded & {"numpy", "distributed", "dask", "experiment", "server"}, loaded
