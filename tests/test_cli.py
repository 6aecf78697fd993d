"""The command line: exit codes through cli.main and once as a real subprocess."""

import subprocess
import sys

import cli


def test_selfcheck_through_main(capsys):
    assert cli.main(["selfcheck"]) == 0
    out = capsys.readouterr().out
    assert "rank [J~_c; Q~] (eq. 45)       18 of 18" in out
    assert out.strip().endswith("ok")


def test_unknown_command_is_bad_input(capsys):
    assert cli.main(["no-such-command"]) == 1
    assert "invalid choice" in capsys.readouterr().err


def test_selfcheck_as_a_subprocess():
    result = subprocess.run(
        [sys.executable, "cli.py", "selfcheck"],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert "closure residual (eq. 35)" in result.stdout
