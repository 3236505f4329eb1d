"""Shared CLI plumbing: domain errors become one line on stderr and exit code 2."""

from __future__ import annotations

import click

from ..compiled import CompileError
from ..model import RobotModelError


class UserError(click.ClickException):
    """A mistake of the user's, printed as ``Error: ...`` with exit code 2."""

    exit_code = 2


def run_main(group: click.Group, argv) -> int:
    """Run the click group; never let a user's mistake end in a traceback."""
    try:
        rv = group.main(args=list(argv), prog_name="symne", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("Aborted.", err=True)
        return 130
    except click.ClickException as e:
        e.show()
        return e.exit_code
    except click.exceptions.Exit as e:
        return e.exit_code
    except (RobotModelError, FileNotFoundError, CompileError) as e:
        click.echo(f"Error: {e}", err=True)
        return 2
    return rv if isinstance(rv, int) else 0
