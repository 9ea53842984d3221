"""PSD plots on log-size axes (matplotlib, headless Agg backend)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from vsikit.psd.distribution import PSD


def cumulative_psd_figure(psds: Mapping[str, PSD], title: str = "Cumulative PSD",
                          styles: Mapping[str, str] | None = None) -> Figure:
    """Cumulative % passing against size (mm, log axis), one line per PSD."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, psd in psds.items():
        style = (styles or {}).get(label, "-")
        ax.semilogx(psd.grid.sieves, psd.passing_pct, style, marker=".", label=label)
    style_cumulative_axes(ax, title)
    return fig


def style_cumulative_axes(ax: Axes, title: str, legend_size: int = 8,
                          legend_loc: Any = "best") -> None:
    """Labels, 0 - 100 % range, log grid, title and legend of a cumulative-passing plot."""
    ax.set_xlabel("sieve size (mm)")
    ax.set_ylabel("cumulative passing (%)")
    ax.set_ylim(0, 100)
    ax.grid(True, which="both", alpha=0.3)
    ax.set_title(title)
    ax.legend(fontsize=legend_size, loc=legend_loc)


def frequency_psd_figure(psds: Mapping[str, PSD], title: str = "Frequency PSD") -> Figure:
    """Mass % per size class, as density per log size, on a log-size axis."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, psd in psds.items():
        g = psd.grid
        lo = g.lower_mm.copy()
        lo[-1] = g.sieves[0] / 2.0
        width = np.log10(g.upper_mm / lo)
        dens = 100.0 * psd.fractions / width
        ax.step(np.append(g.upper_mm[::-1], g.upper_mm[0]),
                np.append(dens[::-1], dens[0]), where="pre", label=label)
    ax.set_xscale("log")
    ax.set_xlabel("particle size (mm)")
    ax.set_ylabel("mass % per decade of size")
    ax.grid(True, which="both", alpha=0.3)
    ax.set_title(title)
    ax.legend(fontsize=8)
    return fig


def lines_figure(x: Sequence[float], series: Mapping[str, Any], xlabel: str,
                 ylabel: str, title: str = "") -> Figure:
    """Simple line plot of several series against one x (e.g. P80 against tip speed)."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, ys in series.items():
        ax.plot(x, ys, marker="o", label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.set_title(title)
    ax.legend(fontsize=8)
    return fig


def save_figure(fig: Figure, path: str | Path) -> Path:
    """Save ``fig`` as PNG at ``path`` (folders created) and close it; return the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return p


def save_figures(figs: Mapping[str, Figure], out_dir: str | Path) -> list[Path]:
    """Save each figure as ``out_dir/<name>.png``; return the paths in order."""
    return [save_figure(fig, Path(out_dir) / f"{name}.png") for name, fig in figs.items()]


def save_psd_plot(psds: Mapping[str, PSD], path: str | Path) -> Path:
    """Save a cumulative PSD plot (log size) as PNG."""
    return save_figure(cumulative_psd_figure(psds), path)
