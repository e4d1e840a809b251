"""The fitness plot (best, mean and worst of each measure per generation) and the agreement plot."""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from terravolve.core import atomic
from terravolve.core.paths import Layout
from terravolve.rank.taste import Agreement
from terravolve.report.history import MEASURE, PERSON, UNDECIDED, GenerationStats, Spread, plotted_measures
from terravolve.report.stamps import DRAWING_VERSION, INPUTS_KEY, digest, stored_key

# Fitness plot colours (matplotlib names / hex), shared with the page's CSS.
PLOT_PERSON = "#f59e0b"
PLOT_MEASURE = "#2563eb"
PLOT_UNDECIDED = "#6b7280"



@dataclass(frozen=True)
class FitnessSeries:
    """What the fitness plot draws for one measure: per generation best, mean, worst, decider."""

    measure: str
    generations: tuple[int, ...]
    best: tuple[float, ...]
    mean: tuple[float, ...]
    worst: tuple[float, ...]
    deciders: tuple[str, ...]

    def generations_decided_by(self, kind: str) -> tuple[int, ...]:
        return tuple(g for g, d in zip(self.generations, self.deciders, strict=True) if d == kind)


def fitness_series(history: Sequence[GenerationStats], measure: str) -> FitnessSeries:
    """The plotted values of ``measure`` (NaN where a generation has no score)."""
    nan = Spread(math.nan, math.nan, math.nan)
    spreads = [s.raw.get(measure, nan) for s in history]
    return FitnessSeries(measure, tuple(s.generation for s in history),
                         tuple(s.best for s in spreads), tuple(s.mean for s in spreads),
                         tuple(s.worst for s in spreads), tuple(s.decider for s in history))


MARKERS = {
    PERSON: dict(marker="*", markersize=15, color=PLOT_PERSON, label="ranked by a person"),
    MEASURE: dict(marker="o", markersize=7, color=PLOT_MEASURE, label="ranked by a measure"),
    UNDECIDED: dict(marker="o", markersize=7, color="white", markeredgecolor=PLOT_UNDECIDED,
                    label="not ranked yet"),
}


def draw_fitness(series: Sequence[FitnessSeries], path: Path, key: str) -> None:
    """Plot each series in its own panel into ``path`` (PNG, atomically)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    panels = max(1, len(series))
    figure = Figure(figsize=(9.0, 3.6 * panels + 0.6), dpi=110, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(panels, 1, squeeze=False)[:, 0]
    if not series:
        axes[0].text(0.5, 0.5, "no generation scored yet", ha="center", va="center",
                     transform=axes[0].transAxes, fontsize=14, color=PLOT_UNDECIDED)
        axes[0].set_axis_off()
    for number, (ax, s) in enumerate(zip(axes, series, strict=False)):
        x = list(s.generations)
        for g in s.generations_decided_by(PERSON):  # a band behind every person-ranked generation
            ax.axvspan(g - 0.4, g + 0.4, color=PLOT_PERSON, alpha=0.15, linewidth=0)
        ax.fill_between(x, s.worst, s.best, color=PLOT_MEASURE, alpha=0.10, linewidth=0)
        ax.plot(x, s.best, color="#15803d", linewidth=1.6, label="best")
        ax.plot(x, s.mean, color=PLOT_MEASURE, linewidth=2.2, label="mean")
        ax.plot(x, s.worst, color="#b91c1c", linewidth=1.6, label="worst")
        for kind, style in MARKERS.items():
            points = [(g, m) for g, m, d in zip(s.generations, s.mean, s.deciders, strict=True) if d == kind]
            if points:
                ax.plot([p[0] for p in points], [p[1] for p in points], linestyle="none",
                        zorder=3, **style)
        ax.set_title(f"{s.measure}: best, mean and worst per generation", loc="left", fontsize=12)
        ax.set_xlabel("generation")
        ax.set_ylabel(s.measure)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        if len(x) == 1:
            ax.set_xlim(x[0] - 1, x[0] + 1)
        ax.grid(True, alpha=0.3)
        if number == 0:  # one legend serves every panel
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, fontsize=9)
    data = io.BytesIO()
    figure.savefig(data, format="png", metadata={"Software": None, INPUTS_KEY: key})
    atomic.write_bytes(path, data.getvalue())


def write_fitness_plot(layout: Layout, history: Sequence[GenerationStats],
                       measures: Sequence[str] | None = None) -> bool:
    """Draw fitness.png unless an up-to-date one exists; True when drawn."""
    names = list(measures) if measures is not None else plotted_measures(history)
    series = [fitness_series(history, name) for name in names]
    key = digest({"version": DRAWING_VERSION, "series": [vars(s) for s in series]})
    if stored_key(layout.fitness_plot) == key:
        return False
    draw_fitness(series, layout.fitness_plot, key)
    return True


def draw_agreement(results: Sequence[Agreement], path: Path, key: str) -> None:
    """Kendall's τ of each measure, and of the left-out taste model, per person-ranked generation."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import MaxNLocator

    figure = Figure(figsize=(9.0, 3.4), dpi=110, layout="constrained")
    FigureCanvasAgg(figure)
    ax = figure.subplots()
    x = [r.generation for r in results]
    names = list(dict.fromkeys(name for r in results for name in r.measures))
    for name in names:
        taus = [r.measures.get(name) for r in results]
        ax.plot(x, [float("nan") if t is None else t for t in taus],
                marker="o", linewidth=1.2, markersize=4, alpha=0.8, label=name)
    taste = [r.taste if r.taste is not None else float("nan") for r in results]
    ax.plot(x, taste, color="black", marker="*", markersize=10, linewidth=2.2, label="taste (left out)")
    ax.axhline(0, color=PLOT_UNDECIDED, linewidth=0.8)
    ax.set_ylim(-1.05, 1.05)
    ax.set_title("how far each measure agrees with you: Kendall's τ per generation you ranked", loc="left",
                 fontsize=12)
    ax.set_xlabel("generation")
    ax.set_ylabel("τ")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    if len(x) == 1:
        ax.set_xlim(x[0] - 1, x[0] + 1)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, fontsize=9)
    data = io.BytesIO()
    figure.savefig(data, format="png", metadata={"Software": None, INPUTS_KEY: key})
    atomic.write_bytes(path, data.getvalue())


def write_agreement_plot(layout: Layout, results: Sequence[Agreement]) -> bool:
    """Draw agreement.png (only for a run a person ranked) unless an up-to-date one exists; True when drawn."""
    if not results:
        layout.agreement_plot.unlink(missing_ok=True)
        return False
    key = digest({"version": DRAWING_VERSION, "agreement": [r.to_dict() for r in results]})
    if stored_key(layout.agreement_plot) == key:
        return False
    draw_agreement(results, layout.agreement_plot, key)
    return True
