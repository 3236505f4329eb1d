"""``symne simulate``: track a motion, inject a fault, detect it with the momentum observer."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from ..errors import pip_install
from ..joints import KINDS, kind_of_letter
from ._common import ROBOT_OPTION_NAMES, UserError, choice_option, load_cli_robot, robot_options

BACKENDS = ("auto", "library", "c", "numpy")


def _numbers(text: str | None, option: str, count: int | None = None):
    """``"400"`` -> 400.0, ``"1,2,3"`` -> [1.0, 2.0, 3.0]; None stays None."""
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise UserError(f"{option}: expected a number or comma-separated numbers, got {text!r}") from None
    if count is not None and len(values) != count:
        raise UserError(f"{option}: expected {count} comma-separated numbers, got {text!r}")
    return values[0] if len(values) == 1 and count is None else values


def _backend(choice: str, robot):
    """The dynamics backend for ``--backend``, its label, and notes on what was skipped (one line each).

    The same in every folder: ``symne.compile`` (cached per user), never a ``generated/`` package
    of the working folder; a stale one there is named in a note, with why it is not used.
    """
    if choice == "library":
        return None, "library", []
    import warnings

    from ..compiled import CompileError, CompileWarning, compile
    from ..control.backends import auto_backend

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", CompileWarning)
        if choice == "auto":
            dyn, label, notes = auto_backend(robot)
        else:
            try:
                dyn = compile(robot, fallback=False, target=choice)
            except CompileError as exc:
                raise UserError(f"--backend c: {exc}; --backend auto falls back to NumPy") from None
            label, notes = f"{'compiled C' if choice == 'c' else 'generated NumPy'} (symne.compile)", []
    notes += [str(w.message) for w in caught if str(w.message) not in notes]
    stale = _local_package_note(robot)
    return dyn, label, notes + ([stale] if stale else [])


def _local_package_note(robot) -> str | None:
    """Why a ``generated/<robot>`` package in the working folder is not used, if there is one."""
    import ast

    from ..codegen.render import identifier

    init = Path("generated") / identifier(robot.name) / "__init__.py"
    if not init.is_file():
        return None
    fingerprint = None
    try:
        for node in ast.parse(init.read_text()).body:
            if isinstance(node, ast.Assign) and [getattr(t, "id", None) for t in node.targets] == [
                "FINGERPRINT"
            ]:
                fingerprint = ast.literal_eval(node.value)
    except (OSError, SyntaxError, ValueError):
        pass
    if fingerprint == robot.fingerprint():
        return None  # the same code symne.compile runs: nothing to say
    return (
        f"{init.parent} in this folder not used: it is stale "
        f"(model {fingerprint}, this robot is {robot.fingerprint()})"
    )


def _check_plot_target(path: str) -> None:
    target = Path(path)
    if target.is_dir():
        raise UserError(f"--plot {path}: is a folder, expected a file name such as run.png")
    if not target.parent.resolve().is_dir():
        raise UserError(f"--plot {path}: folder {target.parent} does not exist")
    if target.suffix.lower() != ".png":
        raise UserError(f"--plot {path}: expected a .png file name")
    try:
        from ..control.plots import require_matplotlib

        require_matplotlib()
    except ImportError:
        raise UserError(f"--plot needs matplotlib: {pip_install('matplotlib')}") from None


@click.command()
@click.argument("robot")
@choice_option(
    "--scenario",
    choices=["collision", "actuator", "none"],
    default="collision",
    help="Fault to inject: a force on a link, a drive losing (or biasing) its torque, or nothing.",
)
@click.option("--link", type=int, help="Collision: the link hit, 1..N (default: the last).")
@click.option("--joint", type=int, help="Actuator fault: the faulty joint, 1..N (default: 2).")
@click.option("--at", "at", type=float, help="Fault onset in s (default: 40% of --duration).")
@click.option(
    "--fault-duration", type=float, default=0.2, show_default=True, help="Fault window length in s."
)
@click.option("--duration", type=float, default=2.0, show_default=True, help="Simulated time in s.")
@click.option("--dt", type=float, default=1e-3, show_default=True, help="Control and observer period in s.")
@click.option(
    "--force", help="Collision force FX,FY,FZ in N, base frame (default: along the most felt direction)."
)
@click.option(
    "--force-magnitude", type=float, default=20.0, show_default=True, help="Default collision force, N."
)
@click.option(
    "--point", help="Collision point X,Y,Z in the link frame, m (default: the link's centre of mass)."
)
@choice_option(
    "--profile",
    choices=["step", "pulse"],
    default="step",
    help="Collision: the full force throughout the window (step), or a half sine over it (pulse).",
)
@click.option(
    "--scale",
    "actuator_scale",
    type=float,
    default=0.0,
    show_default=True,
    help="Actuator fault: fraction of the command delivered.",
)
@click.option(
    "--bias",
    "actuator_bias",
    type=float,
    default=0.0,
    show_default=True,
    help="Actuator fault: torque offset, N m (a force in N for a prismatic joint).",
)
@choice_option(
    "--trajectory",
    choices=["sine", "quintic"],
    default="sine",
    help="Motion tracked: every joint swings from rest, 0.4 rad or 0.05 m each way (sine), or moves rest to "
    "rest by twice that over the whole run (quintic).",
)
@click.option("--kp", help="Controller K_P: a number or one per joint (default: scaled by M, 30 rad/s).")
@click.option("--kd", help="Controller K_D: a number or one per joint.")
@click.option("--lam", help="Controller Lambda: a number or one per joint (default 10).")
@click.option(
    "--observer-gain", default="50", show_default=True, help="Observer K_I in 1/s, or one per joint."
)
@click.option(
    "--threshold",
    default="1",
    show_default=True,
    help="Residual threshold, N m (N for prismatic joints): a number or one per joint.",
)
@choice_option(
    "--ctqd",
    choices=["dual", "sweeps"],
    default="dual",
    help="C^T qd route of the library dynamics backend: O(N) dual numbers or the paper's N sweeps.",
)
@choice_option(
    "--backend",
    choices=BACKENDS,
    default="auto",
    help="Dynamics backend: auto = symne.compile's C, else its generated NumPy, else the library; "
    "c or numpy = that code of symne.compile (c fails with one line if it cannot be built).",
)
@click.option("--plot", "plot_path", metavar="FILE.png", help="Draw errors and residuals to a PNG.")
@click.option("--json", "as_json", is_flag=True, help="Print the results as JSON.")
@robot_options
def simulate(robot, plot_path, as_json, backend, **options):
    """Simulate ROBOT under passivity-based control, inject a fault and detect it.

    ROBOT is a built-in name (symne robots) or a robot file.  The passivity
    controller (paper eq. 8, one NE* sweep, eq. 25) tracks a motion of every
    joint; the fault acts during its window; the momentum observer (eq. 6)
    runs on the logged q, qd and commanded torque.  Reports detection time and
    delay, flagged joints, peak tracking error and false alarms.
    """
    from ..control.scenarios import Scenario, run_scenario

    model = load_cli_robot(robot, **{k: options.pop(k) for k in ROBOT_OPTION_NAMES})
    if plot_path is not None:
        _check_plot_target(plot_path)
    fields = dict(options)
    for name, option in (("kp", "--kp"), ("kd", "--kd"), ("lam", "--lam")):
        fields[name] = _numbers(fields[name], option)
    fields["observer_gain"] = _numbers(fields.pop("observer_gain"), "--observer-gain")
    fields["thresholds"] = _numbers(fields.pop("threshold"), "--threshold")
    for name, option in (("force", "--force"), ("point", "--point")):
        fields[name] = _numbers(fields[name], option, count=3)
    fields["kind"] = fields.pop("scenario")
    dyn, backend_label, notes = _backend(backend, model)
    try:
        scenario = Scenario(**fields)
        progress = _progress_bar(scenario) if not as_json and sys.stderr.isatty() else None
        result = run_scenario(model, scenario, backend=dyn, progress=progress)
    except FloatingPointError as exc:
        raise UserError(f"{exc}; try smaller gains or a shorter --dt") from None
    summary = dict(result.summary, backend=backend_label, backend_notes=notes)
    if plot_path is not None:
        from ..control.plots import plot_scenario

        plot_scenario(result, plot_path)
        summary["plot"] = plot_path
    if as_json:
        click.echo(json.dumps(summary, indent=2))
    else:
        for note in notes:  # after the run: a mistake in the options gets its one line alone
            click.echo(f"note: {note}", err=True)
        click.echo(_report(summary))


def _progress_bar(scenario):
    total = int(round(scenario.duration / scenario.dt))
    bar = click.progressbar(length=total, label="simulating", file=sys.stderr)
    state = {"done": 0}

    def progress(k, steps):
        bar.update(k - state["done"])
        state["done"] = k
        if k >= steps:
            bar.render_finish()

    return progress


def _joints(joints) -> str:
    return ", ".join(str(j) for j in joints) if joints else "none"


#: Per joint letter (symne.joints): its tracking error's unit (shown in milli-units), its force's unit
#: (torque or force) and its kind's name.
_ERROR_UNIT = {k.letter: f"m{k.unit}" for k in KINDS.values()}
_FORCE_UNIT = {k.letter: k.effort_unit for k in KINDS.values()}
_KIND = {k.letter: k.name for k in KINDS.values()}


def _by_kind(values, types: str, text) -> str:
    """``values`` (one per joint) as text, one kind of joint apart from another, each with its unit.

    ``text(values, kind)`` formats the values of one kind.  One kind: ``"1.2 N m"``; both:
    ``"1.2 N m (revolute), 3 N (prismatic)"``.
    """
    parts = []
    for kind in _KIND:
        mine = [v for v, t in zip(values, types, strict=True) if t == kind]
        if mine:
            parts.append((kind, text(mine, kind)))
    if len(parts) == 1:
        return parts[0][1]
    return ", ".join(f"{t} ({_KIND[k]})" for k, t in parts)


def _tracking_lines(s: dict, types: str, faulty: bool) -> list[str]:
    """Peak tracking error, before the fault and at the end: mrad for joints that turn, mm for the others."""
    peak = s["peak_tracking_error_per_joint"]
    before = s["peak_tracking_error_before_fault_per_joint"] if faulty else None
    final = s["final_tracking_error_per_joint"]
    lines = []
    for kind in _KIND:
        index = [i for i, t in enumerate(types) if t == kind]
        if not index:
            continue
        text = f"{1e3 * max(peak[i] for i in index):.3g} {_ERROR_UNIT[kind]}"
        if before is not None:
            text += f", before the fault {1e3 * max(before[i] for i in index):.3g}"
        text += f", at the end {1e3 * max(final[i] for i in index):.3g}"
        which = "" if set(types) == {kind} else f", {_KIND[kind]} joint{'s' if len(index) > 1 else ''}"
        lines.append(f"  peak tracking error{which}: {text}" if which else f"  peak tracking error {text}")
    return lines


def _report(s: dict) -> str:
    n, types = s["dof"], s["joint_types"]
    force = lambda values, kind: f"{_short(values)} {_FORCE_UNIT[kind]}"  # noqa: E731
    lines = [f"{s['robot']} ({n} DOF): {s['duration']:g} s at {1 / s['dt']:g} Hz, {s['trajectory']} motion"]
    lines.append(
        f"  passivity controller (eq. 25, one NE* sweep), "
        f"observer K_I = {_short(s['gains']['observer'])} 1/s, "
        f"thresholds {_by_kind(s['thresholds'], types, force)}, dynamics: {s['backend']}"
    )
    fault = s["fault"]
    if fault is None:
        lines.append("  fault: none")
    elif fault["kind"] == "collision":
        f = ", ".join(f"{x:.3g}" for x in fault["force"])
        lines.append(
            f"  fault: collision on link {fault['link']}, F = ({f}) N ({fault['profile']}), "
            f"{fault['start']:.3f}-{fault['end']:.3f} s"
        )
    else:
        if fault["scale"] == 0 and fault["bias"] == 0:
            what = f"loses its {kind_of_letter(types[fault['joint'] - 1]).effort}"
        else:
            unit = _FORCE_UNIT[types[fault["joint"] - 1]]
            what = f"delivers {fault['scale']:g} x command + {fault['bias']:g} {unit}"
        lines.append(f"  fault: joint {fault['joint']} {what}, {fault['start']:.3f}-{fault['end']:.3f} s")
    if fault is not None:
        if s["detected"]:
            lines.append(
                f"  detected at {s['detection_time']:.3f} s, "
                f"{1e3 * s['detection_delay']:.1f} ms after onset; "
                f"joints flagged: {_joints(s['flagged_joints'])}"
            )
        else:
            lines.append("  NOT detected: no residual crossed its threshold during the fault")
        lines.append(
            "  joints whose true fault torque exceeds the threshold: "
            + _joints(s["joints_above_threshold_in_truth"])
        )
        beyond = s.get("joints_beyond_link")
        if beyond:
            quiet = [j for j in beyond if j not in s["flagged_joints"]]
            lines.append(
                f"  joints beyond link {fault['link']} (cannot feel it): {_joints(beyond)}, "
                f"quiet: {_joints(quiet)}"
            )
    lines += _tracking_lines(
        s, types, fault is not None and s["peak_tracking_error_before_fault"] is not None
    )
    if s["peak_residual_fault_free"] is not None:
        peak = lambda values, kind: f"{max(values):.2e} {_FORCE_UNIT[kind]}"  # noqa: E731
        residual = _by_kind(s["peak_residual_fault_free_per_joint"], types, peak)
        lines.append(f"  peak residual while fault-free: {residual}")
    alarms = s["false_alarms"]
    if alarms:
        first = ", ".join(f"joint {a['joint']} at {a['time']:.3f} s" for a in alarms[:5])
        lines.append(f"  false alarms: {len(alarms)} ({first}{', ...' if len(alarms) > 5 else ''})")
    else:
        lines.append("  false alarms: none")
    if "plot" in s:
        lines.append(f"  plot: {s['plot']}")
    return "\n".join(lines)


def _short(values) -> str:
    values = list(values)
    if all(v == values[0] for v in values):
        return f"{values[0]:g}"
    return "(" + ", ".join(f"{v:g}" for v in values) + ")"
