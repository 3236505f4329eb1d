"""How the files look: print each routine's expressions and lay them out with the Jinja templates.

The templates (the top-level ``templates/`` directory, shipped inside the
package as ``symne/templates``) hold layout only: they receive every expression
already printed, as strings, and arrange them into functions and files.
"""

from __future__ import annotations

import dataclasses
import keyword
import re
from dataclasses import dataclass
from pathlib import Path

import jinja2

from . import observer_step
from .c_parts import c_parts
from .printers import BatchNumPyPrinter, CPrinter, slots
from .routines import Routine, argument_description

TEMPLATES = Path(__file__).resolve().parent.parent / "templates"

#: Target name -> the package files it contributes (template, file name pattern).
TARGET_FILES = {
    "numpy": (("numpy_backend.py.j2", "numpy_backend.py"),),
    "c": (
        ("dynamics.h.j2", "{prefix}_dynamics.h"),
        ("dynamics.c.j2", "{prefix}_dynamics.c"),
        ("build.py.j2", "build.py"),
        ("c_backend.py.j2", "c_backend.py"),
    ),
}
TARGETS = tuple(TARGET_FILES)


@dataclass(frozen=True)
class PackageMeta:
    """Everything about a package that is not a routine."""

    version: str
    robot: str
    robot_argument: str
    fingerprint: str
    dof: int
    joint_types: str
    variant: str
    cse: bool
    targets: tuple[str, ...]
    christoffel: str = "recursion"  # route of the *_christoffel routines
    representation: str = "auto"  # unrolled or looped routines (symne/codegen/looped.py)

    @classmethod
    def of(
        cls,
        robot,
        variant,
        cse: bool,
        targets,
        argument: str | None = None,
        christoffel: str = "recursion",
        representation: str = "auto",
    ) -> PackageMeta:
        """The metadata of a package for ``robot`` (``argument``: how ``codegen.check`` reloads it)."""
        from .. import __version__

        return cls(
            version=__version__,
            robot=robot.name,
            robot_argument=robot.name if argument is None else argument,
            fingerprint=robot.fingerprint(),
            dof=robot.dof,
            joint_types=robot.joint_types,
            variant=str(variant),
            cse=bool(cse),
            targets=tuple(targets),
            christoffel=christoffel,
            representation=representation,
        )

    @property
    def prefix(self) -> str:
        """The robot's name as a C and Python identifier (prefix of every C symbol)."""
        return identifier(self.robot)


def identifier(name: str) -> str:
    """``name`` with every character that cannot be in an identifier replaced by ``_``."""
    ident = re.sub(r"\W", "_", name, flags=re.ASCII) or "robot"
    if ident[0].isdigit():
        ident = "robot_" + ident
    if keyword.iskeyword(ident):
        ident += "_"
    return ident


def environment() -> jinja2.Environment:
    if not TEMPLATES.is_dir():
        raise FileNotFoundError(f"symne's code templates are missing: expected a directory at {TEMPLATES}")
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["pyrepr"] = python_literal
    env.filters["wrap_text"] = wrap_text
    return env


def wrap_text(text: str, width: int, indent: int = 0) -> str:
    """Greedy line wrap that never breaks inside a ````literal````; later lines indented by ``indent``."""
    words = re.findall(r"(?:``.*?``|\S)+", text)
    lines, line = [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    if line:
        lines.append(line)
    return ("\n" + " " * indent).join(lines)


def python_literal(value) -> str:
    """``repr`` with double-quoted strings, the style of the rest of the code base."""
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, tuple):
        items = ", ".join(python_literal(v) for v in value)
        return f"({items},)" if len(value) == 1 else f"({items})"
    if isinstance(value, list):
        return "[" + ", ".join(python_literal(v) for v in value) + "]"
    return repr(value)


def _view(routine: Routine, meta: PackageMeta) -> dict:
    """A routine as the templates see it: names, docs and printed code."""
    spec, n = routine.spec, meta.dof
    c = CPrinter(slots(spec.arguments, n, "c"))
    py = BatchNumPyPrinter(slots(spec.arguments, n, "numpy"))
    shape = routine.shape
    indices = [(k,) if len(shape) == 1 else divmod(k, n) for k in range(len(routine.results))]
    return {
        "name": spec.name,
        "c_name": f"{meta.prefix}_{spec.name}",
        "summary": spec.summary,
        "description": spec.description,
        "route": spec.route,
        # A routine computing the same function as another calls it instead of repeating its code.
        "alias": spec.alias,
        "alias_c_name": f"{meta.prefix}_{spec.alias}" if spec.alias else None,
        "variant": spec.variant or meta.variant,
        "arguments": [{"name": a, "description": argument_description(a)} for a in spec.arguments],
        "argument_names": list(spec.arguments),
        "unused_arguments": [a for a in spec.arguments if a not in routine.used_arguments],
        "shape": shape,
        "size": len(routine.results) if routine.body is None else _size(shape),
        "output_description": spec.output_description,
        "ops_before": routine.ops_before_cse,
        "ops_after": routine.ops_after_cse,
        # Print only for the targets asked for: printing is most of the time of a raw closed form.
        "c": _c_view(routine, c) if "c" in meta.targets else None,
        "numpy": {"body": routine.body["numpy"]}
        if "numpy" in meta.targets and routine.body is not None
        else {
            "temporaries": [(t.name, py.doprint(e)) for t, e in routine.temporaries],
            "results": [(idx, py.doprint(e)) for idx, e in zip(indices, routine.results, strict=True)],
        }
        if "numpy" in meta.targets
        else None,
    }


def _size(shape) -> int:
    size = 1
    for d in shape:
        size *= d
    return size


def _c_view(routine: Routine, printer) -> dict:
    if routine.body is not None:  # the looped representation: printed already
        return {"temporaries": [], "results": [], "split": None, "body": routine.body["c"]}
    temporaries = [(t.name, printer.doprint(e)) for t, e in routine.temporaries]
    results = list(enumerate(printer.doprint(e) for e in routine.results))
    return {
        "temporaries": temporaries,
        "results": results,
        # A large routine is a chain of functions: gcc's time grows about quadratically with a function.
        "split": c_parts(routine.temporaries, temporaries, routine.results, results),
    }


def _observer_view(meta: PackageMeta, routines: list[Routine]) -> dict | None:
    """The C momentum-observer step, in a package with C code and the routine it calls."""
    if "c" not in meta.targets or observer_step.ROUTINE not in {r.name for r in routines}:
        return None
    return observer_step.c_view(meta.prefix, f"{meta.prefix}_{observer_step.ROUTINE}")


def render_package(meta: PackageMeta, routines: list[Routine], progress=None, looped=None) -> dict[str, str]:
    """The files of the package: relative file name -> text.

    ``progress``, if given, is called with a label before each routine is
    printed and before the files are laid out.  ``looped`` is the per-target
    shared code (tables and kernels) of a looped package
    (:func:`symne.codegen.looped.looped_routines`).
    """
    env = environment()
    views = []
    for r in routines:
        if progress is not None:
            progress(f"print {r.name} ({', '.join(meta.targets)})")
        views.append(_view(r, meta))
    if progress is not None:
        progress("lay out the files")
    context = {
        "meta": {
            **dataclasses.asdict(meta),
            "prefix": meta.prefix,
            "function_names": [r.name for r in routines],
            "backends": tuple(f"{t}_backend" for t in meta.targets),
        },
        "routines": views,
        "observer": _observer_view(meta, routines),
        "looped": looped,
    }
    jobs = [("package_init.py.j2", "__init__.py")]
    for target in meta.targets:
        jobs.extend(TARGET_FILES[target])
    return {pattern.format(prefix=meta.prefix): env.get_template(t).render(context) for t, pattern in jobs}
