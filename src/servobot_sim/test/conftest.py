"""Shared fixtures of the simulator's unit tests."""

import pathlib

import numpy as np
import pytest

from servobot_sim.evaluation import load_scenario

ROOT = pathlib.Path(__file__).resolve().parents[3]
PARAMS = ROOT / 'params'


@pytest.fixture
def params_dir():
    return PARAMS


def scenario_for(environment, **kwargs):
    return load_scenario(PARAMS / 'environments' / f'{environment}.yaml',
                         PARAMS / 'gaits.yaml', PARAMS / 'sensor_base.yaml', **kwargs)


@pytest.fixture
def open_scenario():
    return scenario_for('open_arena')


@pytest.fixture
def mountain_scenario():
    return scenario_for('central_mountain')


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
