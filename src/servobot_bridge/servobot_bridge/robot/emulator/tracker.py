"""
The emulator's tracker: each trial's end pose in the frame of its start, as a CSV.

On the bench a user measures where the robot ended up after n cycles of one
gait (tape measure, overhead camera); for the emulated robot this does it.
A trial is a run of walking cycles of one gait between cycles standing
still (gait_trial stops the robot after each trial); its row is what
gait_trial's `poses_csv` and fit_gaits' `--trials` read:
`gait,cycles,x_cm,y_cm,heading_deg`, x forward and y to the left of the
start pose, the heading change counter-clockwise in [-180, 180) degrees.
"""

from __future__ import annotations

import math
import pathlib

HEADER = 'gait,cycles,x_cm,y_cm,heading_deg\n'


class TrialTracker:
    """Write a row per trial to a CSV file as the trials end."""

    def __init__(self, path: str | pathlib.Path):
        self.file = open(path, 'w')
        self.file.write(HEADER)
        self.file.flush()
        self.trials = 0
        self._start: tuple[float, float, float] | None = None  # pose before the trial
        self._gait = -1
        self._cycles = 0
        self._last: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def cycle(self, walking: bool, gait: int, before: tuple, after: tuple) -> None:
        """Record one cycle: whether it walked, its gait, the pose (cm, cm, rad) around it."""
        if self._start is not None and (not walking or gait != self._gait):
            self._write()
        if walking:
            if self._start is None:
                self._start, self._gait, self._cycles = tuple(before), gait, 0
            self._cycles += 1
            self._last = tuple(after)

    def close(self) -> None:
        """Write a trial still under way (the emulator stopped mid-walk), then close."""
        if self._start is not None:
            self._write()
        self.file.close()

    def _write(self) -> None:
        assert self._start is not None
        x0, y0, theta0 = self._start
        x, y, theta = self._last
        c, s = math.cos(theta0), math.sin(theta0)
        dx, dy = x - x0, y - y0
        turn = (math.degrees(theta - theta0) + 180.0) % 360.0 - 180.0
        self.file.write(f'{self._gait},{self._cycles},{c * dx + s * dy:.3f},'
                        f'{-s * dx + c * dy:.3f},{turn:.3f}\n')
        self.file.flush()
        self.trials += 1
        self._start = None
