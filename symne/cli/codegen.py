"""``symne codegen``: standalone NumPy and C code of a robot's dynamics."""

from __future__ import annotations

import time

import click

from ._common import choice_option, load_cli_robot, robot_options, robot_options_given


@click.command()
@click.argument("robot")
@click.option(
    "--out",
    "out_dir",
    default=None,
    metavar="DIR",
    help="Package directory to write (replaced atomically)  [default: generated/ROBOT]",
)
@click.option(
    "--target",
    "targets",
    default="numpy,c",
    show_default=True,
    metavar="LIST",
    help="Comma-separated targets to generate: numpy, c (modules numpy_backend, c_backend).",
)
@click.option(
    "--variant",
    default="0001",
    show_default=True,
    help="NE* variant behind coriolis_matrix_ne and passivity_torque (0001, 1110 or christoffel).",
)
@click.option(
    "--christoffel",
    "christoffel",
    type=click.Choice(["recursion", "closed-form"]),
    default="recursion",
    show_default=True,
    help="Route of the *_christoffel functions: NE* with every bit weighted 1/2, or the Lagrangian "
    "closed form (the paper's comparison, N <= 7).",
)
@choice_option(
    "--representation",
    choices=("auto", "unrolled", "looped", "composite"),  # symne.codegen.looped.REPRESENTATIONS (slow import)
    default="auto",
    help="Straight-line code, loops over per-link tables whose bodies are one link of NE*, or M and the "
    "Christoffel C by composite bodies; auto chooses by size (composite bodies where they take fewer "
    "operations, and from N = 8; loops for the rest from N = 8 and for the other N-sweep matrices from "
    "N = 6 in a dense chain).",
)
@click.option(
    "--no-cse",
    is_flag=True,
    help="Write the closed-form functions as raw expanded expressions (the paper's MATLAB setting).",
)
@click.option("-q", "--quiet", is_flag=True, help="No progress lines on stderr.")
@robot_options
def codegen(robot, out_dir, targets, variant, christoffel, representation, no_cse, quiet, **robot_choice):
    """Generate the dynamics of ROBOT (a built-in name or a robot file) as NumPy and C code.

    The output is a Python package with one module per target: numpy_backend
    (target numpy: NumPy only) and, for target c, a C99 header and source (no
    allocation, only libm) with c_backend, which builds the C into an extension
    with cffi on first use.  Both modules have the same functions:
    mass_matrix, gravity_torques, coriolis_vector, coriolis_matrix_christoffel,
    coriolis_matrix_ne, coriolis_transpose_qd, momentum, inverse_dynamics,
    passivity_torque, and the Christoffel and paper's-route variants of some.  The
    *_christoffel functions come from the recursion with every bit weighted 1/2
    (any N); --christoffel closed-form derives them from the Christoffel symbols
    of M instead (the paper's comparison, N <= 7).
    """
    from ..codegen import generate_package

    start = time.perf_counter()
    # With chain options the robot is loaded here; without, by name, so the package can name its source.
    if robot_options_given(robot_choice):
        robot = load_cli_robot(robot, **robot_choice)

    def progress(step, total, label):
        if not quiet:
            click.echo(f"[{step}/{total}] {label} ({time.perf_counter() - start:.1f} s)", err=True)

    path = generate_package(
        robot,
        out_dir,
        targets=targets,
        variant=variant,
        cse=not no_cse,
        progress=progress,
        christoffel=christoffel,
        representation=representation,
    )
    click.echo(f"wrote {path} in {time.perf_counter() - start:.1f} s")
