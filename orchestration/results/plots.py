"""PNG plots after the paper's Figs. 3-6: tracking, error, command, pressures, estimates."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import pandas as pd


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def plain_text(text: str) -> str:
    """``text`` as matplotlib draws it literally: ``$`` would start mathtext (a scenario
    named ``a$b`` would break the plot), so it is escaped."""
    return text.replace("$", r"\$")


def save_run_plots(frame: pd.DataFrame, out: Path, title: str = "") -> list[Path]:
    """tracking.png, error.png, command.png, pressures.png, estimates.png (those with data)."""
    plt = _pyplot()
    title = plain_text(title)
    t = frame["time"]
    paths = []
    if "controller.x_ref" in frame and "plant.x" in frame:
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.plot(t, frame["controller.x_ref"] * 1e3, "k--", label="x_d (desired)")
        ax.plot(t, frame["plant.x"] * 1e3, label="x (piston)")
        ax.set(xlabel="t [s]", ylabel="position [mm]", title=f"{title}: tracking (Fig. 3a)")
        ax.legend()
        paths.append(_save(fig, out / "tracking.png"))
    if "controller.e" in frame:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(t, frame["controller.e"] * 1e3)
        ax.set(xlabel="t [s]", ylabel="e = x - x_d [mm]", title=f"{title}: error (Fig. 3b)")
        ax.grid(True)
        paths.append(_save(fig, out / "error.png"))
    if "controller.u" in frame:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        ax.plot(t, frame["controller.u"])
        ax.set(xlabel="t [s]", ylabel="u [V]", title=f"{title}: valve command")
        ax.grid(True)
        paths.append(_save(fig, out / "command.png"))
    press = [c for c in ("plant.p1", "plant.p2") if c in frame]
    if press:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        for c in press:
            ax.plot(t, frame[c] / 1e6, label=c.split(".")[1])
        ax.set(xlabel="t [s]", ylabel="pressure [MPa]", title=f"{title}: chamber pressures")
        ax.legend()
        ax.grid(True)
        paths.append(_save(fig, out / "pressures.png"))
    est = [f"controller.phi{i}_hat" for i in range(1, 5) if f"controller.phi{i}_hat" in frame]
    if est:
        fig, axes = plt.subplots(len(est), 1, figsize=(8, 1.8 * len(est) + 1), sharex=True)
        axes = axes if len(est) > 1 else [axes]
        for ax, c in zip(axes, est, strict=True):
            ax.plot(t, frame[c])
            ax.set_ylabel(c.split(".")[1])
            ax.grid(True)
        axes[0].set_title(f"{title}: parameter estimates (Fig. 4)")
        axes[-1].set_xlabel("t [s]")
        paths.append(_save(fig, out / "estimates.png"))
    return paths


def save_comparison_plots(frames: Mapping[str, pd.DataFrame], out: Path,
                          title: str = "") -> list[Path]:
    """Overlay of several controllers (Figs. 5-6): compare_tracking, _error, _command."""
    plt = _pyplot()
    title = plain_text(title)
    paths = []
    first = next(iter(frames.values()))
    panels = [("plant.x", 1e3, "position [mm]", "compare_tracking.png", "tracking (Figs. 5a, 6a)"),
              ("controller.e", 1e3, "e [mm]", "compare_error.png", "error (Figs. 5b, 6b)"),
              ("controller.u", 1.0, "u [V]", "compare_command.png", "command")]
    for col, scale, label, name, what in panels:
        if not any(col in f for f in frames.values()):
            continue
        fig, ax = plt.subplots(figsize=(8, 4))
        if col == "plant.x" and "controller.x_ref" in first:
            ax.plot(first["time"], first["controller.x_ref"] * scale, "k--", label="x_d")
        for law, frame in frames.items():
            if col in frame:
                ax.plot(frame["time"], frame[col] * scale, label=law, lw=1)
        ax.set(xlabel="t [s]", ylabel=label, title=f"{title}: {what}")
        ax.legend()
        ax.grid(True)
        paths.append(_save(fig, out / name))
    return paths
