"""How the files look: print each routine's expressions and lay them out with the Jinja templates.

The templates (the top-level ``templates/`` directory, shipped inside the
package as ``symne/templates``) hold layout only: they receive every expression
already printed, as strings, and arrange them into functions and files.  What
each target prints and which files it writes is its entry in
:mod:`.targets`; this module only runs the registered targets a package asks for.
"""

from __future__ import annotations

import dataclasses
import keyword
import re
from dataclasses import dataclass
from pathlib import Path

import jinja2

from .routines import Routine, argument_description
from .targets import BUILT_IN, target, target_names, template_dirs

TEMPLATES = Path(__file__).resolve().parent.parent / "templates"

#: The default targets of a package: the built-in ones (see :mod:`.targets` for all registered).
TARGETS = BUILT_IN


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


def environment(extra_dirs=()) -> jinja2.Environment:
    """The Jinja environment of symne's templates, then ``extra_dirs`` (a registered target's own)."""
    if not TEMPLATES.is_dir():
        raise FileNotFoundError(f"symne's code templates are missing: expected a directory at {TEMPLATES}")
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader([str(TEMPLATES), *map(str, extra_dirs)]),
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
    """A routine as the templates see it: names, docs, and its printed code under each target's name."""
    spec = routine.spec
    view = {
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
        "shape": routine.shape,
        "size": len(routine.results) if routine.body is None else _size(routine.shape),
        "output_description": spec.output_description,
        "ops_before": routine.ops_before_cse,
        "ops_after": routine.ops_after_cse,
    }
    for name in target_names():
        if name in view:
            raise ValueError(f"target {name!r}: the name clashes with a routine field of the templates")
        # Print only for the targets asked for: printing is most of the time of a raw closed form.
        view[name] = target(name).print_routine(routine, meta.dof) if name in meta.targets else None
    return view


def _size(shape) -> int:
    size = 1
    for d in shape:
        size *= d
    return size


def render_package(
    meta: PackageMeta, routines: list[Routine], progress=None, robot=None, looped=None
) -> dict[str, str]:
    """The files of the package: relative file name -> text.

    ``progress``, if given, is called with a label before each routine is
    printed and before the files are laid out.  ``robot``, if given, is passed
    to the targets' ``package_view`` (see :mod:`.targets`).  ``looped`` is the
    per-target shared code (tables and kernels) of a package with routines in
    the looped representation (:func:`symne.codegen.looped.looped_routines`).
    """
    env = environment(template_dirs(meta.targets))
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
            "backends": tuple(target(t).backend for t in meta.targets if target(t).backend),
        },
        "routines": views,
        "looped": looped,
    }
    jobs = [("package_init.py.j2", "__init__.py")]
    for name in meta.targets:
        chosen = target(name)
        if chosen.package_view is not None:
            extra = chosen.package_view(meta, routines, robot)
            if set(extra) & {"meta", "routines"}:
                raise ValueError(f"target {name!r}: its package_view may not replace 'meta' or 'routines'")
            context.update(extra)
        jobs.extend(chosen.files)
    return {pattern.format(prefix=meta.prefix): env.get_template(t).render(context) for t, pattern in jobs}
