"""``--plot FILE.png``: time per call against N on log axes, one panel per quantity, one line per route.

matplotlib is optional (the ``plot`` and ``bench`` extras) and runs on the
non-interactive Agg backend, so plotting works on a headless machine.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ArgumentError, SymneError, pip_install
from ..files import atomic_path
from .cases import GROUPS
from .runner import BenchResult

__all__ = ["PlotUnavailableError", "plot_scaling"]

PLOT_INSTALL_HINT = f"--plot needs matplotlib: {pip_install('matplotlib')}"


class PlotUnavailableError(SymneError):
    """matplotlib is not installed; the message is a one-line install hint."""


# One colour per backend, one line style per kind of route, so a route reads the same in every panel.
_COLOURS = {
    "symne numeric": "tab:green",
    "generated NumPy": "tab:olive",
    "generated C from Python": "tab:blue",
    "generated C, C loop": "tab:purple",
    "symne.compile": "tab:cyan",
    "Pinocchio": "tab:red",
    "Robotics Toolbox": "tab:orange",
}
_MARKERS = "osD^v<>pXh*"


def _style(backend: str, route: str) -> dict:
    if "no CSE" in route:
        line = ":"
    elif "closed form" in route or "Christoffel" in route or "matrices" in route:
        line = "--"
    else:
        line = "-"
    return {"color": _COLOURS.get(backend, "tab:gray"), "linestyle": line}


def _series(result: BenchResult, group: str) -> dict[tuple[str, str], list[tuple[int, float]]]:
    """``(backend, route) -> [(N, seconds per call), ...]`` for the timed cases of one group."""
    series: dict[tuple[str, str], list[tuple[int, float]]] = {}
    for r in result.robots:
        for c in r.cases:
            if c.group == group and c.status == "ok" and c.timing is not None:
                series.setdefault((c.backend, c.route), []).append((r.dof, c.timing.per_call))
    return {k: sorted(v) for k, v in series.items()}


def _codegen_series(result: BenchResult) -> tuple[dict, dict]:
    """Operation counts and generation CPU seconds against N, from the generated packages."""
    ops: dict[str, list[tuple[int, float]]] = {}
    cpu: dict[str, list[tuple[int, float]]] = {}
    wanted = {
        ("raw", "coriolis_matrix_christoffel", "after_cse"): "C closed form, expanded (no CSE)",
        ("cse", "coriolis_matrix_christoffel", "before_cse"): "C closed form, as a tree (no sharing)",
        ("cse", "coriolis_matrix_christoffel", "after_cse"): "C closed form, CSE",
        ("cse", "coriolis_matrix_ne", "after_cse"): "C* NE*, CSE",
        ("rec", "coriolis_matrix_christoffel", "after_cse"): "C by NE* christoffel, CSE",
        ("cse", "coriolis_transpose_qd", "after_cse"): "C^T qd O(N), CSE",
        ("cse", "passivity_torque", "after_cse"): "passivity NE*, CSE",
    }
    for r in result.robots:
        for rec in r.codegen:
            for (kind, routine, which), label in wanted.items():
                counts = rec.get("operation_counts", {}).get(routine)
                if rec["package"] == kind and counts:
                    ops.setdefault(label, []).append((r.dof, counts[which]))
            if rec["package"] == "raw":
                label = "raw package: closed-form C, no CSE"
            elif rec["package"] == "rec":
                label = "recursion package: Christoffel C by NE* christoffel"
            elif "coriolis_matrix_christoffel" in rec["routines"]:
                label = "CSE package: closed form and NE* routines"
            else:
                label = "CSE package: NE* routines only (N above the closed-form cap)"
            cpu.setdefault(label, []).append((r.dof, rec["generate_cpu_seconds"]))
    return {k: sorted(v) for k, v in ops.items()}, {k: sorted(v) for k, v in cpu.items()}


def _axes(ax, result, title, ylabel):
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("N (joints)")
    ax.set_ylabel(ylabel)
    dofs = sorted({r.dof for r in result.robots})
    ax.set_xticks(dofs)
    ax.set_xticklabels([str(n) for n in dofs], fontsize=7)
    ax.minorticks_off()
    ax.grid(True, which="major", alpha=0.3)
    # Below the panel: with a dozen routes a legend inside would hide the lines.
    ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)


def plot_scaling(result: BenchResult, path) -> Path:
    """Write the scaling figure to ``path`` (PNG), atomically.

    One panel per quantity (time per call against N, log axes, one line per
    backend and route), then the operation counts and the code-generation
    CPU time of the generated packages against N.

    Raises
    ------
    PlotUnavailableError
        Without matplotlib.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotUnavailableError(PLOT_INSTALL_HINT) from None
    path = Path(path)
    groups = [g for g in GROUPS if _series(result, g)]
    if not groups:
        raise ArgumentError("nothing to plot: no case was timed")
    ops, cpu = _codegen_series(result)
    panels = len(groups) + bool(ops) + bool(cpu)
    cols = 2 if panels > 1 else 1
    rows = (panels + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(7.5 * cols, 6.5 * rows), squeeze=False)
    flat = list(axes.flat)
    for ax, group in zip(flat, groups, strict=False):
        for k, ((backend, route), points) in enumerate(sorted(_series(result, group).items())):
            ns, ts = zip(*points, strict=True)
            ax.plot(
                ns,
                ts,
                marker=_MARKERS[k % len(_MARKERS)],
                markersize=4,
                label=f"{backend}: {route}",
                **_style(backend, route),
            )
        _axes(ax, result, GROUPS[group], "time per call [s]")
    extra = flat[len(groups) :]
    for data, title, ylabel in (
        (ops, "operations per generated function", "operations"),
        (cpu, "code generation (derive, CSE, print), one run", "CPU time [s]"),
    ):
        if not data:
            continue
        ax = extra.pop(0)
        for k, (label, points) in enumerate(data.items()):
            ns, vs = zip(*points, strict=True)
            ax.plot(ns, vs, marker=_MARKERS[k % len(_MARKERS)], markersize=4, label=label)
        _axes(ax, result, title, ylabel)
    for ax in extra:
        ax.set_visible(False)
    m = result.machine
    fig.suptitle(f"symne bench: median time per call, {m['cpu']} ({m['cores']} cores)", fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.985))
    try:
        with atomic_path(path, suffix=".png") as tmp:
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        plt.close(fig)
    return path
