"""``symne bench``: the paper's Sect. V comparison, and more, timed on this machine."""

from __future__ import annotations

import threading
import time
from dataclasses import replace
from pathlib import Path

import click

from ._common import UserError, load_cli_robot, robot_options, robot_options_given

# Raw closed form of a dense random chain: 360 000 operations in C at N = 5
# (20 s to derive, minutes to compile), 3.5 million at N = 6 (6 min to derive).
CHAIN_RAW_MAX_DOF = 5


class _Progress:
    """Progress lines on stderr, each with the seconds since the start.

    A step that runs long (a compiler on a large function) gets a line every
    ``every`` seconds saying it is still running, so the run never goes
    silent for minutes.
    """

    def __init__(self, enabled: bool, every: float = 30.0):
        self.enabled, self.every = enabled, every
        self.start = self.last = time.monotonic()
        self.message = ""
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._beat, name="symne-bench-progress", daemon=True)

    def __enter__(self):
        if self.enabled:
            self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()

    def _say(self, text: str) -> None:
        click.echo(f"  [{time.monotonic() - self.start:5.0f} s] {text}", err=True)
        self.last = time.monotonic()

    def __call__(self, message: str) -> None:
        if self.enabled:
            with self._lock:
                self.message = message
                self._say(message)

    def _beat(self) -> None:
        while not self._stop.wait(min(1.0, self.every / 2)):
            with self._lock:
                if self.message and time.monotonic() - self.last >= self.every:
                    self._say(f"... still running: {self.message}")


def _writable(path: Path, option: str) -> Path:
    if path.is_dir():
        raise UserError(f"{option} {path}: is a folder, expected a file name")
    if not path.parent.is_dir():
        raise UserError(f"{option} {path}: folder {path.parent} does not exist")
    return path


@click.command()
@click.argument("robot", required=False)
@click.option(
    "--dof", "dof_text", metavar="N|A-B|LIST", help="Random spatial chains with N joints: 7, 2-12, 20,50."
)
@click.option("--repeat", type=click.IntRange(min=1), default=5, show_default=True, help="Timed repetitions.")
@click.option(
    "--min-time",
    type=click.FloatRange(min=0.0, min_open=True),
    default=0.1,
    show_default=True,
    help="Seconds each repetition lasts at least.",
)
@click.option(
    "--closed-form-max-dof",
    type=click.IntRange(min=0),
    default=7,
    show_default=True,
    help="Largest N for the closed-form routes (their generation grows fast).",
)
@click.option(
    "--raw-max-dof",
    type=click.IntRange(min=0),
    default=None,
    help="Largest N for the raw (no-CSE) closed form [default: --closed-form-max-dof for ROBOT, "
    f"{CHAIN_RAW_MAX_DOF} for --dof chains, whose dense parameters make it ~10x larger per joint].",
)
@click.option(
    "--generated-max-dof",
    type=click.IntRange(min=0),
    default=12,
    show_default=True,
    help="Largest N for generated NE* code.",
)
@click.option(
    "--raw-c",
    is_flag=True,
    help="Also compile the raw closed form to C when it is large (lwr3: over 4 minutes of gcc, twice); "
    "by default only the small ones are compiled, and every one is timed in NumPy, as in the paper.",
)
@click.option("--no-c-loop", is_flag=True, help="Skip timing generated C inside a C loop.")
@click.option("--no-libraries", is_flag=True, help="Skip Pinocchio and the Robotics Toolbox.")
@click.option(
    "--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of states and chains."
)
@click.option("--json", "json_path", type=click.Path(path_type=Path), help="Also write the results as JSON.")
@click.option("--plot", "plot_path", type=click.Path(path_type=Path), help="Also plot time against N (PNG).")
@click.option(
    "--keep",
    "keep_dir",
    type=click.Path(path_type=Path, file_okay=False),
    help="Keep the generated packages in this folder (default: a temporary one).",
)
@click.option("-q", "--quiet", is_flag=True, help="No progress lines on stderr.")
@robot_options
def bench(
    robot,
    dof_text,
    repeat,
    min_time,
    closed_form_max_dof,
    raw_max_dof,
    generated_max_dof,
    raw_c,
    no_c_loop,
    no_libraries,
    seed,
    json_path,
    plot_path,
    keep_dir,
    quiet,
    **robot_choice,
):
    """Time the Coriolis terms by every route: closed form against the NE* recursion (paper, Sect. V).

    ROBOT is a built-in name or a robot file; --dof N benchmarks seeded random
    spatial chains instead (or as well).  Every case is checked against the
    numeric API before it is timed; the table gives calls, total time, median
    time per call and the ratio to the fastest case of each quantity.
    """
    from ..bench.chains import parse_dofs, random_dh_robot
    from ..bench.report import format_table, write_json
    from ..bench.runner import BenchOptions
    from ..bench.runner import bench as run_bench
    from ..bench.timing import TimingOptions

    if robot is None and dof_text is None:
        raise UserError("expected a ROBOT (e.g. lwr3) or --dof N (e.g. --dof 2-12)")
    dofs = parse_dofs(dof_text) if dof_text is not None else []
    if json_path is not None:
        _writable(json_path, "--json")
    if plot_path is not None:
        _writable(plot_path, "--plot")
        from ..bench.plot import PLOT_INSTALL_HINT

        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise UserError(PLOT_INSTALL_HINT) from None
    if keep_dir is not None:
        try:
            keep_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"--keep {keep_dir}: cannot create the folder ({exc.strerror})") from None

    options = BenchOptions(
        timing=TimingOptions(repeat=repeat, min_time=min_time),
        closed_form_max_dof=closed_form_max_dof,
        raw_max_dof=closed_form_max_dof if raw_max_dof is None else raw_max_dof,
        generated_max_dof=generated_max_dof,
        raw_c=raw_c,
        c_loop=not no_c_loop,
        libraries=not no_libraries,
        seed=seed,
        work_dir=keep_dir,
    )
    chain_options = replace(options, raw_max_dof=CHAIN_RAW_MAX_DOF if raw_max_dof is None else raw_max_dof)
    if robot is None and robot_options_given(robot_choice):
        raise UserError("--base, --tip, --gravity and --lock: apply to a ROBOT")
    robots = ([load_cli_robot(robot, **robot_choice)] if robot is not None else []) + [
        (random_dh_robot(n, seed), chain_options) for n in dofs
    ]

    with _Progress(enabled=not quiet) as progress:
        result = run_bench(robots, options, progress)
    click.echo(format_table(result), nl=False)
    if json_path is not None:
        write_json(result, json_path)
        click.echo(f"wrote {json_path}")
    if plot_path is not None:
        from ..bench.plot import plot_scaling

        plot_scaling(result, plot_path)
        click.echo(f"wrote {plot_path}")
