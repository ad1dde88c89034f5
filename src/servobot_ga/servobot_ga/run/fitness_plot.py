"""
One run's fitness curve, in the style of the paper's Fig. 4 (matplotlib, no display needed).

The run folder's fitness.png (run/folder.py); lab/plots.py draws several runs at once.
Drawn with matplotlib's object API (a Figure on its own Agg canvas), not pyplot:
no global state, so the coordinator can draw it in a thread of its own, and
fixed margins instead of tight_layout, a third of the drawing's CPU time.
"""

import pathlib

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def plot_fitness(logbook: list[dict], path: str | pathlib.Path, title: str) -> None:
    """Write a PNG of elite and mean fitness (% of the maximum) per generation."""
    generations = [r['generation'] for r in logbook]
    figure = Figure(figsize=(6, 4), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    axes.plot(generations, [r['best_pct'] for r in logbook], color='black', label='elite')
    axes.plot(generations, [r['mean_pct'] for r in logbook], color='grey', label='mean')
    axes.set_xlabel('generation')
    axes.set_ylabel('fitness (% of maximum)')
    axes.set_ylim(0, 100)
    axes.set_title(title)
    axes.legend(loc='lower right')
    axes.grid(alpha=0.3)
    figure.subplots_adjust(left=0.11, right=0.97, bottom=0.12, top=0.92)
    figure.savefig(path)
