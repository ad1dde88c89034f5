"""
Fitness curves of several runs, in the style of the paper's Fig. 4 (no display needed).

One run's curve (its fitness.png) is run/fitness_plot.py's.
"""

import pathlib

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402


def plot_fitness_runs(logbooks: list[list[dict]], path: str | pathlib.Path,
                      title: str) -> None:
    """Write the mean over runs of elite and mean fitness with standard-deviation bands."""
    length = min(len(log) for log in logbooks)
    best = np.array([[r['best_pct'] for r in log[:length]] for log in logbooks])
    mean = np.array([[r['mean_pct'] for r in log[:length]] for log in logbooks])
    x = np.arange(length)
    figure, axes = plt.subplots(figsize=(6, 4), dpi=100)
    for values, colour, label in ((best, 'black', 'elite'), (mean, 'dimgrey', 'mean')):
        centre, spread = values.mean(axis=0), values.std(axis=0)
        axes.fill_between(x, centre - spread, centre + spread, color='lightgrey', alpha=0.7)
        axes.plot(x, centre, color=colour, label=label)
    axes.set_xlabel('generation')
    axes.set_ylabel('fitness (% of maximum)')
    axes.set_ylim(0, 100)
    axes.set_title(f'{title} ({len(logbooks)} runs)')
    axes.legend(loc='lower right')
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
