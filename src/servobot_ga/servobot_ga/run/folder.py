"""
A run's output folder: parameters, per-generation CSV, best design, checkpoint, plot.

Nothing here is overwritten silently: a folder that exists is refused unless
the run resumes from it; files are written to a temporary name and renamed,
so a crash (even SIGKILL) leaves either the old or the new file, never half.
One coordinator at a time owns a folder: it holds an flock on run.lock, which
the kernel releases however the process ends (SIGKILL included).
"""

import csv
import fcntl
import io
import os
import pathlib
from typing import Any, Mapping, Sequence

import numpy as np
from servobot_sim.model.config import ConfigError
from servobot_sim.model.design import DesignBatch, save_design
import yaml

from servobot_ga.run.fitness_plot import plot_fitness

CSV_FIELDS = ('generation', 'best', 'mean', 'std', 'min', 'best_pct', 'mean_pct', 'std_pct',
              'min_pct', 'successes', 'best_successes', 'best_sensors', 'best_sensor_names',
              'robot_steps', 'wall_time_s')


def atomic_write(path: str | pathlib.Path, data: bytes) -> None:
    """Replace path's contents with data, durably: a crash leaves the old or the new file."""
    path = pathlib.Path(path)
    tmp = path.with_name(path.name + '.tmp')
    with open(tmp, 'wb') as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


class RunFolder:
    """The files of one run under output_dir/run_name."""

    def __init__(self, path: str | pathlib.Path) -> None:
        self.path = pathlib.Path(path)
        self.params = self.path / 'params.yaml'
        self.stats = self.path / 'stats.csv'
        self.best_design = self.path / 'best_design.yaml'
        self.gen0_best_design = self.path / 'gen0_best_design.yaml'
        self.validated_design = self.path / 'validated_design.yaml'
        self.checkpoint = self.path / 'checkpoint.npz'
        self.plot = self.path / 'fitness.png'
        self.lock = self.path / 'run.lock'
        self._lock_handle = None
        self.resumed_params: dict[str, Any] = {}  # params.yaml of the run resumed, if any

    def create(self, resume: bool, params: Mapping[str, Any]) -> None:
        """
        Create and lock the folder, or lock and check it for a resume.

        Raises ConfigError when refused: the folder is another coordinator's, or
        exists (without resume), or cannot be resumed, or cannot be created.
        """
        new = not self.path.exists()
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._acquire_lock()
            self._check_or_start(resume, params)
        except OSError as error:
            self._give_up(new)
            raise ConfigError('coordinator parameters', 'output_dir', str(self.path.parent),
                              f'cannot hold the run folder ({error.strerror})') from None
        except ConfigError:
            self._give_up(new)
            raise

    def _give_up(self, new: bool) -> None:
        """
        Release the folder, and remove it if this refused start created it.

        A resume under a mistyped run name would otherwise leave an empty folder.
        """
        held = self._lock_handle is not None
        self.release()
        if new and held:
            try:
                self.lock.unlink()
                self.path.rmdir()
            except OSError:
                pass

    def _acquire_lock(self):
        if self._lock_handle is not None:  # this owner holds it already
            return
        handle = open(self.lock, 'a+')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or 'unknown'
            handle.close()
            raise ConfigError('coordinator parameters', 'run_name', self.path.name,
                              f'the run folder {self.path} is in use by another coordinator '
                              f'(PID {holder})') from None
        handle.truncate(0)
        handle.write(f'{os.getpid()}\n')
        handle.flush()
        self._lock_handle = handle  # held until the process ends

    def release(self) -> None:
        """Give up the folder (the kernel does so too when the process ends)."""
        if self._lock_handle is not None:
            self._lock_handle.close()
            self._lock_handle = None

    def _check_or_start(self, resume, params):
        if resume:
            if not self.checkpoint.exists():
                raise ConfigError('coordinator parameters', 'resume', True,
                                  f'no checkpoint to resume from at {self.checkpoint}')
            saved = yaml.safe_load(self.params.read_text()) if self.params.exists() else {}
            self.resumed_params = dict(saved)
            changed = {k: (saved.get(k), v) for k, v in params.items()
                       if k not in RESUMABLE and saved.get(k) != v}
            if changed:
                raise ConfigError('coordinator parameters', next(iter(changed)),
                                  changed[next(iter(changed))],
                                  f'differs from the run being resumed in {self.params} '
                                  '(saved, now); only these may change: '
                                  + ', '.join(sorted(RESUMABLE - {'resume'})))
            # The folder says what the run is now: more generations, other workers.
            now = dict(params, resume=saved.get('resume', False))
            if now != saved:
                atomic_write(self.params, yaml.safe_dump(now, sort_keys=True).encode())
            return
        if any(p != self.lock for p in self.path.iterdir()):
            raise ConfigError('coordinator parameters', 'run_name', self.path.name,
                              f'the run folder {self.path} already exists; set resume: true '
                              'to continue it or choose another run_name')
        atomic_write(self.params, yaml.safe_dump(params, sort_keys=True).encode())

    def write_stats(self, logbook: Sequence[Mapping[str, Any]]) -> None:
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=CSV_FIELDS, extrasaction='ignore')
        writer.writeheader()
        writer.writerows(logbook)
        atomic_write(self.stats, buffer.getvalue().encode())

    def append_stats(self, record: Mapping[str, Any]) -> None:
        new = not self.stats.exists()
        with open(self.stats, 'a', newline='') as handle:
            writer = csv.DictWriter(handle, fieldnames=CSV_FIELDS, extrasaction='ignore')
            if new:
                writer.writeheader()
            writer.writerow(record)

    def write_best_design(self, designs: DesignBatch, metadata: Mapping[str, Any]) -> None:
        save_design(self.best_design, designs, 0, metadata)
        if metadata.get('generation') == 0:
            # What random designs already do, for comparison with the evolved ones.
            save_design(self.gen0_best_design, designs, 0, metadata)

    def write_validated_design(self, designs: DesignBatch,
                               metadata: Mapping[str, Any]) -> None:
        save_design(self.validated_design, designs, 0, metadata)

    def save_checkpoint(self, state: dict[str, Any]) -> None:
        buffer = io.BytesIO()
        np.savez(buffer, **state)
        atomic_write(self.checkpoint, buffer.getvalue())

    def load_checkpoint(self) -> dict[str, np.ndarray]:
        with np.load(self.checkpoint, allow_pickle=False) as data:
            return {key: data[key] for key in data.files}

    def write_plot(self, logbook: list[dict], title: str) -> None:
        tmp = self.plot.with_name('fitness.tmp.png')
        plot_fitness(logbook, tmp, title)
        os.replace(tmp, self.plot)


# Parameters that may change when a run resumes: they do not change its result.
RESUMABLE = {'resume', 'local_workers', 'request_timeout_s', 'no_worker_timeout_s',
             'batches_per_worker', 'checkpoint_every', 'plot_every', 'generations',
             'validation_top', 'validation_starts', 'min_workers', 'min_chunk_designs',
             'verify_fraction', 'worker_group', 'progress_period_s'}
