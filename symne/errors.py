"""The errors a user of symne can cause, under one base class.

Every mistake a user can make -- a bad robot file or model, an output file or
folder that cannot be written, a bad argument to a function or a command, a
build that cannot run -- raises a subclass of :class:`SymneError` with a
one-line message that names the file, field or argument and what was
expected.  A program can catch them all with ``except symne.SymneError``;
the ``symne`` command prints the message as one ``Error:`` line and exits
with code 2.  Anything else that escapes is a bug in symne, and is left to
show its traceback.

The classes also derive from the built-in exception a caller would have
caught before they existed (``ValueError``, ``TypeError``), so older code
keeps working.
"""

from __future__ import annotations

import sys

__all__ = ["SymneError", "ArgumentError", "ArgumentTypeError", "BuildError", "pip_install"]


def pip_install(*packages: str) -> str:
    """The command that installs ``packages`` for the Python running symne (its venv, if it has one).

    For messages about an optional dependency that is missing: ``pip install x``
    on its own may reach another interpreter, and ``symne[extra]`` names a
    package index entry a clone of the project does not have.
    """
    return f"{sys.executable} -m pip install {' '.join(packages)}"


class SymneError(Exception):
    """Base class of every error a user of symne can cause.

    The message is one line: what is wrong, where (file, joint, field or
    argument), and what was expected.
    """


class ArgumentError(SymneError, ValueError):
    """A bad value for an argument of a public function or an option of a command.

    The message starts with the argument's name, e.g.
    ``jobs: expected a positive number of worker processes, got 0``.
    """


class ArgumentTypeError(ArgumentError, TypeError):
    """An argument of the wrong kind, e.g. something that is not a :class:`symne.Robot`."""


class BuildError(SymneError, RuntimeError):
    """Compiled code cannot be built here: no C compiler, no cffi, or the build failed.

    The message names what is missing and how to get it.
    """
