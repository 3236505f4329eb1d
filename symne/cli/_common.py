"""Shared CLI plumbing: a user's mistake becomes one line on stderr and exit code 2.

The one place where errors are mapped: every :class:`symne.SymneError` the
library raises (bad robot file, bad argument, unwritable output, failed
build) and every file-system error is printed as ``Error: ...`` on one line;
the commands themselves do not catch and re-word them.
"""

from __future__ import annotations

import click

from ..errors import SymneError


class UserError(click.ClickException):
    """A mistake in the command line itself (not caught by the library), printed as ``Error: ...``, exit 2."""

    exit_code = 2


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def run_main(group: click.Group, argv) -> int:
    """Run the click group; never let a user's mistake end in a traceback."""
    try:
        rv = group.main(args=list(argv), prog_name="symne", standalone_mode=False)
    except click.exceptions.Abort:
        click.echo("Aborted.", err=True)
        return 130
    except click.UsageError as e:  # one line too, not click's three (usage, hint, error)
        hint = f" (see {e.ctx.command_path} -h)" if e.ctx is not None else ""
        click.echo(f"Error: {e.format_message()}{hint}", err=True)
        return 2
    except click.ClickException as e:
        e.show()
        return e.exit_code
    except click.exceptions.Exit as e:
        return e.exit_code
    except SymneError as e:
        click.echo(f"Error: {_one_line(e)}", err=True)
        return 2
    except OSError as e:  # a file the user named cannot be read or written
        where = f"{e.filename}: " if e.filename else ""
        click.echo(f"Error: {where}{e.strerror or _one_line(e)}", err=True)
        return 2
    return rv if isinstance(rv, int) else 0
