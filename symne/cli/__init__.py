"""The ``symne`` command line: a thin click layer over the library.

Each command lives in its own module and is registered below.  Domain errors
(bad robot files, bad arguments) become one line on stderr and exit code 2,
never a traceback.
"""

from __future__ import annotations

import sys

import click

from .. import __version__
from ._common import run_main


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="symne")
def cli():
    """symne: modified Newton-Euler dynamics, skew-consistent Coriolis matrices and code generation."""


def _register():
    from .robots import info, robots

    cli.add_command(robots)
    cli.add_command(info)
    from .bench import bench

    cli.add_command(bench)
    from .simulate import simulate

    cli.add_command(simulate)
    from .codegen import codegen

    cli.add_command(codegen)
    from .verify import verify

    cli.add_command(verify)
    from .cache import cache

    cli.add_command(cache)


_register()


def main(argv=None):
    """Console entry point."""
    # The memory bound guards the symne process itself, not a caller's (argv given: called from Python).
    return run_main(cli, argv if argv is not None else sys.argv[1:], guard=argv is None)
