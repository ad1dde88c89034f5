"""
One run's fitness curve, in the style of the paper's Fig. 4 (matplotlib, no display needed).

The run folder's fitness.png (run/folder.py); lab/plots.py draws several runs at once.
"""

import pathlib

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)


def plot_fitness(logbook: list[dict], path: str | pathlib.Path, title: str) -> None:
    """Write a PNG of elite and mean fitness (% of the maximum) per generation."""
    generations = [r['generation'] for r in logbook]
    figure, axes = plt.subplots(figsize=(6, 4), dpi=100)
    axes.plot(generations, [r['best_pct'] for r in logbook], color='black', label='elite')
    axes.plot(generations, [r['mean_pct'] for r in logbook], color='grey', label='mean')
    axes.set_xlabel('generation')
    axes.set_ylabel('fitness (% of maximum)')
    axes.set_ylim(0, 100)
    axes.set_title(title)
    axes.legend(loc='lower right')
    axes.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
