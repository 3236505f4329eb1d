"""A picture of a scenario run: tracking errors above, residuals against thresholds below.

Matplotlib is optional (the ``plot`` extra).  The figure is drawn with the
Agg backend (no display needed) and written atomically: to a temporary file
beside the target, then renamed, so a failed run leaves no half-written PNG.
"""

from __future__ import annotations

import numpy as np

from ..errors import pip_install
from ..files import atomic_path

__all__ = ["plot_scenario", "require_matplotlib"]


def require_matplotlib():
    """``matplotlib.pyplot`` on the Agg backend, or an ImportError saying how to install it."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise ImportError(f"plotting needs matplotlib: {pip_install('matplotlib')}") from exc
    return plt


def plot_scenario(result, path: str, dpi: int = 120) -> str:
    """Draw a :class:`~symne.control.scenarios.ScenarioResult` to a PNG file; return the path."""
    plt = require_matplotlib()
    log, obs, summary = result.log, result.observer, result.summary
    robot = result.robot
    t = log.time
    n = robot.dof
    colors = plt.get_cmap("tab10")(np.arange(n) % 10)
    fig, (ax_e, ax_r) = plt.subplots(2, 1, figsize=(10, 7), sharex=True, constrained_layout=True)

    # x 1000: rad -> mrad, m -> mm.
    units = sorted({f"m{j.kind.unit}" for j in robot.joints}, reverse=True)  # mrad before mm
    unit = " or ".join(units)
    for i in range(n):
        ax_e.plot(t, 1e3 * log.error[:, i], color=colors[i], lw=1.2, label=f"joint {i + 1}")
    ax_e.set_ylabel(f"tracking error e = q_d - q [{unit}]")

    for i in range(n):
        ax_r.plot(t, obs.residual[:, i], color=colors[i], lw=1.4)
        if np.any(log.u_fault[:, i] != 0):
            ax_r.plot(t, log.u_fault[:, i], color=colors[i], lw=0.9, ls=":", alpha=0.9)
    thresholds = np.asarray(result.thresholds)
    if np.allclose(thresholds, thresholds[0]):
        for sign in (1, -1):
            ax_r.axhline(sign * thresholds[0], color="0.3", ls="--", lw=1.0)
        ax_r.text(
            t[-1],
            thresholds[0],
            f"threshold \u00b1{thresholds[0]:g} N m ",
            ha="right",
            va="bottom",
            fontsize=8,
            color="0.3",
        )
    else:
        for i in range(n):
            for sign in (1, -1):
                ax_r.axhline(sign * thresholds[i], color=colors[i], ls="--", lw=0.7, alpha=0.6)
    ax_r.set_ylabel("residual r [N m or N]  (dotted: true u_f)")
    ax_r.set_xlabel("time [s]")

    fault = result.fault
    for ax in (ax_e, ax_r):
        if fault is not None:
            ax.axvspan(fault.start, fault.end, color="tab:red", alpha=0.12, lw=0)
        if summary.get("detection_time") is not None:
            ax.axvline(summary["detection_time"], color="tab:red", lw=1.0)
        ax.grid(True, alpha=0.3)
    if summary.get("detection_time") is not None:
        ax_r.annotate(
            f" detected at {summary['detection_time']:.3f} s",
            xy=(summary["detection_time"], 1.0),
            xycoords=("data", "axes fraction"),
            va="top",
            fontsize=8,
            color="tab:red",
        )
    for j, crossed in summary.get("first_crossing", {}).items():
        i = int(j) - 1
        k = int(np.searchsorted(t, crossed))
        ax_r.plot(t[k], obs.residual[k, i], "o", ms=4, color=colors[i])
    handles = [plt.Line2D([], [], color=colors[i], lw=1.5) for i in range(n)]
    fig.legend(handles, [f"joint {i + 1}" for i in range(n)], loc="outside right upper", fontsize=8)

    fig.suptitle(_title(summary), fontsize=11)
    try:
        with atomic_path(path, suffix=".png") as tmp:
            fig.savefig(tmp, dpi=dpi, format="png")
    finally:
        plt.close(fig)
    return path


def _title(summary: dict) -> str:
    kind = "actuator fault" if summary["scenario"] == "actuator" else summary["scenario"]
    head = f"{summary['robot']}: {kind}"
    fault = summary.get("fault")
    if fault is None:
        alarms = len(summary["false_alarms"])
        return f"{head}, no fault, {alarms} false alarm{'s' if alarms != 1 else ''}"
    where = f"link {fault['link']}" if fault["kind"] == "collision" else f"joint {fault['joint']}"
    window = f"{fault['start']:.3g}-{fault['end']:.3g} s (shaded)"
    if summary["detected"]:
        flagged = summary["flagged_joints"]
        joints = ", ".join(str(j) for j in flagged)
        plural = "s" if len(flagged) > 1 else ""
        found = f"detected after {1e3 * summary['detection_delay']:.1f} ms, joint{plural} {joints} flagged"
    else:
        found = "not detected"
    return f"{head} on {where}, {window}: {found}"
