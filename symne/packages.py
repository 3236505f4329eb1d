"""Import a generated package from its folder, outside ``sys.path``; forget it again.

Kept apart from :mod:`symne.codegen` (which imports SymPy, symengine and Jinja) so that loading a
cached :func:`symne.compile` build imports none of them.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path


def import_package(path, name: str):
    """Import the generated package in folder ``path`` as the module ``name``.

    For packages outside ``sys.path`` (tests, benchmarks, several robots at
    once).  On failure nothing of ``name`` is left in ``sys.modules``.
    """
    path = Path(path)
    spec = importlib.util.spec_from_file_location(
        name, path / "__init__.py", submodule_search_locations=[str(path)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        forget_package(name)
        raise
    return module


def forget_package(name: str) -> None:
    """Drop the module ``name`` and its submodules from ``sys.modules``."""
    for key in [k for k in sys.modules if k == name or k.startswith(name + ".")]:
        del sys.modules[key]
