"""The command line speaks one way: every refusal is one line, ``polyrl COMMAND: error:
...`` (argparse's own included, which printed a 20-line usage block first), lists come
after a colon, and --help shows a default only where it says something."""

from __future__ import annotations

import pytest

from polyrl.cli.main import build_parser, main


@pytest.mark.parametrize(
    ("argv", "start"),
    [
        (
            ["train", "--env-kwargs", "threshold=yes"],
            "polyrl train: error: argument --env-kwargs: ",
        ),
        (
            ["train", "--hidden-sizes", "32", "32"],
            "polyrl train: error: unrecognized arguments: 32",
        ),
        (["sweep"], "polyrl sweep: error: the following arguments are required: file"),
        (["nope"], "polyrl: error: argument COMMAND: invalid choice: 'nope'"),
    ],
)
def test_an_argument_error_is_one_line_naming_the_command(argv, start, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--out", str(tmp_path / "x")] if argv[0] == "train" else argv)
    assert exit_.value.code == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(start), line
    assert line.endswith("--help)")
    assert not (tmp_path / "x").exists()


def test_an_unknown_name_sets_its_list_off(capsys, tmp_path):
    assert main(["train", "--agent", "ppo", "--out", str(tmp_path / "x")]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("polyrl train: error: unknown agent 'ppo'; valid: ddpg, sac, ")
    assert main(["train", "--agent", "ddgp", "--out", str(tmp_path / "x")]) == 2
    [line] = capsys.readouterr().err.strip().splitlines()
    assert "unknown agent 'ddgp'; did you mean 'ddpg' or 'sb3-ddpg'? Valid: ddpg, " in line


def _help(parser, command):
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices[command].format_help()


@pytest.mark.parametrize("command", ["train", "sweep", "benchmark", "tune", "evaluate", "report"])
def test_help_shows_no_empty_or_meaningless_default(command):
    text = " ".join(_help(build_parser(), command).split())  # lines joined as read
    assert "(default: None)" not in text
    assert "(default: True)" not in text and "(default: False)" not in text
    assert "[]" not in text
    assert ") (default:" not in text  # a default the help states already, shown twice


def test_sweep_help_points_to_a_document_not_a_module():
    text = " ".join(_help(build_parser(), "sweep").split())
    assert 'README.md, under "A sweep file"' in text and "polyrl.experiments" not in text
