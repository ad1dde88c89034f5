"""
One evolution run: the run loop (shared with the benchmarks), its parameters, the run folder.

parameters.py is the coordinator's parameter schema; validation.py scores the
final designs from fresh starts; fitness_plot.py draws the run's fitness.png.
"""
