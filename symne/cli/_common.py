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


# A group called without a command (click >= 8.2 raises this UsageError with the help as its message).
_NO_ARGS_IS_HELP = getattr(click.exceptions, "NoArgsIsHelpError", ())


def run_main(group: click.Group, argv, guard: bool = True) -> int:
    """Run the click group; never let a user's mistake end in a traceback, nor memory grow unbounded.

    ``guard=False`` (commands run inside another program, such as a test process whose own memory is
    not the command's) skips the memory bound unless ``SYMNE_MAX_MEMORY`` is set.
    """
    import os

    from ..memory import MemoryGuard, MemoryLimitError

    limit = -1 if guard or os.environ.get("SYMNE_MAX_MEMORY") else None
    try:
        with MemoryGuard("symne " + " ".join(list(argv)[:1]), limit=limit):
            rv = group.main(args=list(argv), prog_name="symne", standalone_mode=False)
    except MemoryLimitError as e:
        click.echo(f"Error: {e}", err=True)
        return 3
    except click.exceptions.Abort:
        click.echo("Aborted.", err=True)
        return 130
    except _NO_ARGS_IS_HELP as e:  # `symne` or `symne cache` alone: its help, as -h shows it
        click.echo(e.format_message())
        return 2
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


# --- the robot a command works on: ROBOT plus --base/--tip/--gravity/--lock, the same everywhere ------

_ROBOT_OPTIONS = (
    click.option(
        "--base", default=None, metavar="LINK", help="URDF/MJCF: the link taken as the fixed base [root]."
    ),
    click.option(
        "--tip", default=None, metavar="LINK", help="URDF/MJCF: the link the chain ends at [the only end]."
    ),
    click.option(
        "--gravity",
        "gravity_text",
        default=None,
        metavar="GX,GY,GZ",
        help="Gravity in m/s^2: world frame for URDF/MJCF, base frame for TOML [the file's].",
    ),
    click.option(
        "--lock",
        "lock_items",
        multiple=True,
        metavar="JOINT=VALUE",
        help="URDF/MJCF: hold JOINT at VALUE (rad or m); joints off the chain are merged at their "
        "lock position, 0 unless given. Repeatable.",
    ),
)


# The keyword names the options arrive under, for commands that collect ``**options``.
ROBOT_OPTION_NAMES = ("base", "tip", "gravity_text", "lock_items")


def choice_option(*names: str, choices, default: str, help: str):
    """A click option taking one of ``choices``, its default shown in ``--help``.

    Every command's one-of-several options read the same way (click's own one-line error
    names the option and the choices), and a new one is one line of names and one of help.
    """
    return click.option(
        *names, type=click.Choice(list(choices)), default=default, show_default=True, help=help
    )


def robot_options(command):
    """Add ``--base``, ``--tip``, ``--gravity`` and ``--lock`` to a command (see :func:`load_cli_robot`)."""
    for option in reversed(_ROBOT_OPTIONS):
        command = option(command)
    return command


def _gravity(text):
    if text is None:
        return None
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3:
        raise UserError(f"--gravity {text}: expected three numbers gx,gy,gz such as 0,0,-9.81")
    return values


def _lock(items) -> dict:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = None
        if not sep or not name or number is None:
            raise UserError(f"--lock {item}: expected JOINT=VALUE such as panda_finger_joint1=0.02")
        out[name.strip()] = number
    return out


def robot_options_given(robot_choice) -> bool:
    """True if any of ``--base``, ``--tip``, ``--gravity`` or ``--lock`` was given."""
    return any(v not in (None, ()) for v in robot_choice.values())


def load_cli_robot(robot, base=None, tip=None, gravity_text=None, lock_items=()):
    """The robot of a command: ``symne.load_robot`` with the shared options."""
    from ..loaders import load_robot

    options = {"base": base, "tip": tip, "gravity": _gravity(gravity_text), "lock": _lock(lock_items) or None}
    return load_robot(robot, **options)  # its errors reach run_main, which prints them as one line
