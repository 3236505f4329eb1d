"""The CLI group itself: version, help, one-line errors."""

import subprocess
import sys
from pathlib import Path

import symne
from symne.cli import main


def test_version(capsys):
    assert main(["--version"]) == 0
    assert symne.__version__ in capsys.readouterr().out


def test_short_and_long_help(capsys):
    assert main(["-h"]) == 0
    short = capsys.readouterr().out
    assert main(["--help"]) == 0
    assert capsys.readouterr().out == short
    assert "robots" in short


def test_unknown_command_is_one_line_and_non_zero(capsys):
    assert main(["no-such-command"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("Error:") and "no-such-command" in err[-1]
    assert not any("Traceback" in line for line in err)


def test_cli_shim_equals_console_script():
    root = Path(__file__).resolve().parent.parent
    shim = subprocess.run(
        [sys.executable, str(root / "cli.py"), "--version"], capture_output=True, text=True, check=True
    )
    assert shim.stdout.strip().endswith(symne.__version__)


def test_cli_py_without_the_dependencies_says_install_first_in_one_line():
    # python -S: no site-packages, as in a fresh clone before pip install (issue 13, item 10).
    shim = Path(__file__).resolve().parents[1] / "cli.py"
    run = subprocess.run([sys.executable, "-S", str(shim), "--version"], capture_output=True, text=True)
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.count("\n") == 1 and run.stderr.startswith("Error: symne's dependencies are not")
    assert "pip install -e ." in run.stderr
