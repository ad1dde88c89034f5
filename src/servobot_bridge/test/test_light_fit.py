"""The light calibration fit recovers a known table from synthetic readings, and says where not."""

import pathlib

import numpy as np
import pytest
from servobot_sim.model.config import ConfigError
from servobot_sim.model.sensor_base import KIND_INFRARED, KIND_ULTRAVIOLET

from servobot_bridge.bags.bag_files import BagError, BagWriter, project_typestore
from servobot_bridge.robot.calibrate_lights import main as calibrate_main, raw_light_messages, \
    RAW_LIGHT_TYPE
from servobot_bridge.robot.calibration import load_calibration
from servobot_bridge.robot.light_fit import (CalibrationFitError, fit_calibration,
                                             read_readings_csv, readings_from_segments)

PARAMS = pathlib.Path(__file__).resolve().parents[3] / 'params'
SHIPPED = load_calibration(PARAMS / 'light_calibration.yaml')
# A "true" sensor that differs from the shipped table: 30 % slower, plus an offset.
TRUE_KINDS = {'infrared': KIND_INFRARED, 'ultraviolet': KIND_ULTRAVIOLET}
DISTANCES = [5, 10, 20, 40, 80, 120, 200, 300, 434]
# The bridge's raw_light message as issue 12 defines it (header, uint16[8] readings).


def true_reading(kind, distance):
    return 1.3 * SHIPPED.reading_at(TRUE_KINDS[kind], distance) + 25.0


def synthetic_rows(rng, per_distance=6, noise=0.04):
    rows = []
    for kind in TRUE_KINDS:
        for distance in DISTANCES:
            mean = true_reading(kind, distance)
            for value in mean * (1 + noise * rng.standard_normal(per_distance)):
                rows.append((kind, float(distance), float(np.clip(np.round(value), 0, 65535))))
    rows += [('dark', None, float(v)) for v in rng.normal(31000, 300, 5).round()]
    return rows


def test_recovers_the_true_table_within_its_stated_uncertainty():
    z = []
    for seed in range(10):
        fits, dark, _ = fit_calibration(synthetic_rows(np.random.default_rng(seed)))
        for kind, fit in fits.items():
            assert list(fit.distance_cm) == DISTANCES
            z += list((fit.reading - true_reading(kind, fit.distance_cm)) / fit.standard_error)
        assert abs(dark - 31000) < 600
    z = np.abs(np.array(z))
    # 6 readings: the error over its SE is Student's t with 5 degrees of freedom.
    assert 0.83 <= np.mean(z < 2.0) <= 0.97 and z.max() < 8
    fits, _, _ = fit_calibration(synthetic_rows(np.random.default_rng(0)))
    shipped = SHIPPED.reading_at(KIND_ULTRAVIOLET, np.array(DISTANCES, dtype=float))
    assert np.all(np.abs(fits['ultraviolet'].reading - shipped)[3:]
                  > 5 * fits['ultraviolet'].standard_error[3:])


def test_says_where_readings_are_not_monotonic():
    rows = synthetic_rows(np.random.default_rng(1), noise=0.0)
    swapped = [(k, d, true_reading(k, 80) - 5 if (k, d) == ('infrared', 120) else r)
               for k, d, r in rows]
    with pytest.raises(CalibrationFitError) as error:
        fit_calibration(swapped)
    message = str(error.value)
    assert 'infrared: mean reading' in message and 'at 120 cm is not above' in message
    assert 'at 80 cm' not in message.split('is not above')[0] and 'ultraviolet' not in message


def test_too_few_readings_and_no_dark():
    rows = [r for r in synthetic_rows(np.random.default_rng(2)) if r[0] != 'dark']
    rows = [r for r in rows if not (r[0] == 'ultraviolet' and r[1] == 40)] + \
        [('ultraviolet', 40.0, true_reading('ultraviolet', 40))]
    with pytest.raises(CalibrationFitError) as error:
        fit_calibration(rows)
    assert 'ultraviolet: fewer than min_readings = 3 readings at 40 cm (1)' in str(error.value)
    assert 'no dark reading' in str(error.value)
    fits, dark, _ = fit_calibration(rows, min_readings=1, dark_reading=30000)
    assert dark == 30000


def test_one_kind_alone_is_refused_naming_the_other():
    # The table (and the bridge) needs both kinds: readings of one lamp say which is missing.
    rows = [r for r in synthetic_rows(np.random.default_rng(3)) if r[0] != 'infrared']
    with pytest.raises(CalibrationFitError) as error:
        fit_calibration(rows)
    assert str(error.value) == ('infrared: no readings (the table holds both kinds, infrared '
                                'and ultraviolet: measure both lamps)')


def test_cli_writes_a_table_the_bridge_loads(tmp_path, capsys):
    path = tmp_path / 'readings.csv'
    rows = synthetic_rows(np.random.default_rng(3))
    path.write_text('kind,distance_cm,reading\n' + ''.join(
        f'{k},{"" if d is None else d},{r}\n' for k, d, r in rows))
    out = tmp_path / 'lights.yaml'
    calibrate_main(['--readings', str(path), '--out', str(out)])
    assert capsys.readouterr().out.strip().splitlines()[-1] == \
        f'kinds=2 distances=9+9 out={out}'
    calibration = load_calibration(out)
    fits, _, _ = fit_calibration(read_readings_csv(path))
    assert np.allclose(calibration.reading[KIND_INFRARED], fits['infrared'].reading, atol=0.06)
    assert (tmp_path / 'lights_uncertainty.yaml').exists()


def test_cli_errors_in_one_line(tmp_path, capsys):
    path = tmp_path / 'readings.csv'
    path.write_text('kind,distance_cm,reading\ninfrared,10,70000\n')
    with pytest.raises(SystemExit) as exit_code:
        calibrate_main(['--readings', str(path), '--out', str(tmp_path / 'o.yaml')])
    error = capsys.readouterr().err
    assert exit_code.value.code == 2 and error.count('\n') == 1
    assert str(path) in error and "'line 2: reading'" in error
    with pytest.raises(ConfigError, match='must be one of'):
        path.write_text('kind,distance_cm,reading\ninfra,10,700\n')
        read_readings_csv(path)


def light_bag(path, typestore, samples):
    """Write a bag of LightReadings on /bridge/raw_light from (seconds, readings) samples."""
    from rosbags.typesys.stores.ros2_jazzy import builtin_interfaces__msg__Time as Time, \
        std_msgs__msg__Header as Header
    message_class = typestore.types[RAW_LIGHT_TYPE]
    writer = BagWriter(path, typestore=typestore)
    writer.add_topic('/bridge/raw_light', RAW_LIGHT_TYPE)
    for seconds, readings in samples:
        stamp = int((100 + seconds) * 1e9)
        message = message_class(Header(Time(stamp // 10**9, stamp % 10**9), 'base_link'),
                                step=0, frame_seq=0, tactile=0,
                                readings=np.array(readings, dtype=np.uint16))
        data = typestore.serialize_cdr(message, RAW_LIGHT_TYPE)
        writer.write('/bridge/raw_light', stamp, data)
    writer.close()


def test_readings_from_a_raw_light_bag(tmp_path):
    store = project_typestore()
    assert RAW_LIGHT_TYPE in store.fielddefs  # the bridge's own message, as built
    rng = np.random.default_rng(4)
    samples, segments = [], []
    for index, distance in enumerate(DISTANCES):
        start = 10.0 * index
        segments.append((start + 1, start + 9, 0, float(distance)))  # IR front faces the lamp
        for t in np.arange(start, start + 10, 0.5):
            readings = [30000] * 8
            readings[0] = int(true_reading('infrared', distance) * (1 + 0.02 *
                                                                    rng.standard_normal()))
            samples.append((t, readings))
    samples += [(t, [30000] * 8) for t in np.arange(90.0, 95.0, 0.5)]  # lamp off
    light_bag(tmp_path / 'bag', store, samples)
    messages = raw_light_messages(tmp_path / 'bag', typestore=store)
    assert len(messages) == len(samples) and messages[0][0] == 0.0
    rows = readings_from_segments(messages, segments + [(90.5, 94.5, 0, None)])
    fits, dark, _ = fit_calibration(rows + [('ultraviolet', d, true_reading('ultraviolet', d))
                                            for d in DISTANCES for _ in range(3)])
    assert np.all(np.abs(fits['infrared'].reading - true_reading('infrared', np.array(
        DISTANCES, dtype=float))) < 5 * fits['infrared'].standard_error)
    # 1.0 to 9.0 s every 0.5 s, both ends included
    assert dark == 30000 and fits['infrared'].count[0] == 17


def test_a_bag_without_the_message_type_is_a_clear_error(tmp_path):
    store = project_typestore()
    store.fielddefs.pop(RAW_LIGHT_TYPE, None)
    with pytest.raises(BagError, match='LightReadings is not installed here'):
        raw_light_messages(tmp_path / 'missing', typestore=store)
