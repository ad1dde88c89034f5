"""
Deployment: turn a design YAML into a mounting sheet for building the robot.

    ros2 run servobot_bridge mounting_sheet --design results/RUN/best_design.yaml --out sheet

writes sheet.png (the 30 x 30 cm sensor base seen from above, front up: which
sensors to fit, where each points, its cone and range) and sheet.md (the same
as a table, with the RCTIME cutoff of each light sensor for the firmware and
the bridge, and the 13 rules).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
import math
import pathlib
from typing import Any, TYPE_CHECKING

import matplotlib

matplotlib.use('Agg')
from matplotlib.patches import Rectangle, Wedge  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
from servobot_sim.cli import cli_error, parse_arguments  # noqa: E402
from servobot_sim.model.config import ConfigError  # noqa: E402
from servobot_sim.model.design import load_design  # noqa: E402
from servobot_sim.model.paths import output_dir, resolve  # noqa: E402
from servobot_sim.model.sensor_base import (KIND_TACTILE, load_sensor_base,  # noqa: E402
                                            NUM_SENSORS, SENSOR_KINDS, SENSOR_NAMES)
from servobot_sim.plotting import KIND_COLOURS  # noqa: E402

from servobot_bridge.robot.calibration import load_calibration  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.transforms import Bbox
    from servobot_sim.model.design import DesignBatch
    from servobot_sim.model.sensor_base import SensorBase

    from servobot_bridge.robot.calibration import LightCalibration


def sheet_rows(designs: DesignBatch, base: SensorBase,
               calibration: LightCalibration) -> list[dict[str, Any]]:
    """One row per sensor: name, fitted, heading, range, cutoff, rule gait."""
    cutoffs = dict(zip(range(4, NUM_SENSORS), calibration.cutoffs(designs)))
    rows = []
    for k in range(NUM_SENSORS):
        tactile = SENSOR_KINDS[k] == KIND_TACTILE
        rows.append({
            'sensor': SENSOR_NAMES[k], 'fit': bool(designs.enabled[0, k]),
            'heading_deg': float(designs.heading_deg[0, k]) % 360.0,
            'range_cm': base.tactile_reach_cm if tactile else float(designs.range_cm[0, k]),
            'cutoff': None if tactile else int(round(cutoffs[k])),
            'rule_gait': int(designs.rule_gait[0, k])})
    return rows


def spread_angles(wanted_deg: Sequence[float], min_gap_deg: float) -> list[float]:
    """
    Move angles (deg) apart until circular neighbours are at least min_gap_deg apart.

    Each keeps its order and moves as little as the pushing allows; used to put
    the labels on a ring round the base without overlaps.
    """
    n = len(wanted_deg)
    if n < 2:
        return list(wanted_deg)
    gap = min(min_gap_deg, 360.0 / n)
    order = sorted(range(n), key=lambda i: wanted_deg[i] % 360.0)
    angles = [wanted_deg[i] % 360.0 for i in order]
    for _ in range(500):
        moved = False
        for j in range(n):
            a, b = angles[j], angles[(j + 1) % n] + (360.0 if j == n - 1 else 0.0)
            deficit = gap - (b - a)
            if deficit > 1e-6:
                angles[j] -= deficit / 2
                angles[(j + 1) % n] += deficit / 2
                moved = True
        if not moved:
            break
    out = [0.0] * n
    for j, i in enumerate(order):
        out[i] = angles[j]
    return out


LABEL_RING_CM = 44.0  # labels sit on this circle round the base centre, outside every cone


def draw_sheet(designs: DesignBatch, base: SensorBase, rows: Sequence[Mapping[str, Any]],
               path: str | pathlib.Path, title: str) -> list[Bbox]:
    """Draw the sheet; return the window extents of the sensor labels (for checking)."""
    from matplotlib.lines import Line2D
    figure, axes = plt.subplots(figsize=(7.5, 7.5), dpi=100)
    half = base.base_size_cm / 2
    # Drawn with the robot's forward axis pointing up: plot (x, y) = (-left, forward).
    axes.add_patch(Rectangle((-half, -half), 2 * half, 2 * half, fill=False, lw=2))
    axes.annotate('', xy=(0, half + 8), xytext=(0, half + 1),
                  arrowprops={'arrowstyle': '->', 'lw': 2})
    axes.text(0, 0, 'front\n\u2191', ha='center', va='center', fontsize=9)
    reach_drawn = 18.0
    tips, labels = [], []
    for k, row in enumerate(rows):
        forward, left = base.mount_xy[k]
        px, py = -left, forward
        kind = int(SENSOR_KINDS[k])
        colour = KIND_COLOURS[kind]
        axes.plot(px, py, 'o', color=colour if row['fit'] else 'lightgrey', ms=9)
        if not row['fit']:
            continue
        # heading is counter-clockwise from forward; forward is up in the drawing
        up_angle = 90.0 + row['heading_deg']
        spread = base.spread_deg[k]
        radius = base.tactile_reach_cm if kind == KIND_TACTILE else reach_drawn
        axes.add_patch(Wedge((px, py), radius, up_angle - spread / 2, up_angle + spread / 2,
                             color=colour, alpha=0.35))
        label = f'{row["sensor"]}\n{row["heading_deg"]:.0f}°'
        if kind != KIND_TACTILE:
            label += f', {row["range_cm"]:.0f} cm\ncutoff {row["cutoff"]}'
        tips.append((px + radius * math.cos(math.radians(up_angle)),
                     py + radius * math.sin(math.radians(up_angle)), colour))
        labels.append(label)
    wanted = [math.degrees(math.atan2(y, x)) for x, y, _ in tips]
    texts = []
    for (x, y, colour), label, angle in zip(tips, labels, spread_angles(wanted, 34.0)):
        lx = LABEL_RING_CM * math.cos(math.radians(angle))
        ly = LABEL_RING_CM * math.sin(math.radians(angle))
        axes.plot([x, lx * 0.86], [y, ly * 0.86], color=colour, lw=0.8, alpha=0.8)
        texts.append(axes.text(lx, ly, label, fontsize=7, ha='center', va='center'))
    kinds = [(KIND_COLOURS[kind], name) for kind, name in
             ((0, 'tactile'), (1, 'infrared'), (2, 'ultraviolet'))] + \
        [('lightgrey', 'not fitted')]
    axes.legend(handles=[Line2D([], [], marker='o', ls='', color=c, ms=8, label=name)
                         for c, name in kinds], loc='lower left', fontsize=7, ncol=4)
    axes.set_xlim(-60, 60)
    axes.set_ylim(-60, 60)
    axes.set_aspect('equal')
    axes.set_title(title)
    axes.set_xlabel('cm (robot seen from above, front up; light cones not to scale)')
    figure.tight_layout()
    figure.savefig(path)
    renderer = figure.canvas.get_renderer()  # type: ignore[attr-defined]  # Agg's canvas
    extents = [text.get_window_extent(renderer) for text in texts]
    plt.close(figure)
    return extents


def sheet_markdown(rows: Sequence[Mapping[str, Any]], designs: DesignBatch, title: str) -> str:
    lines = [f'# Mounting sheet: {title}', '',
             'Fit only the sensors marked yes. Headings are counter-clockwise from the '
             "robot's forward axis; light cutoffs are RCTIME readings (2 us units): a light "
             'sensor detects when its reading is at or below its cutoff.', '',
             '| sensor | fit | heading (deg) | range (cm) | RCTIME cutoff | rule gait |',
             '|---|---|---|---|---|---|']
    for row in rows:
        cutoff = '' if row['cutoff'] is None else str(row['cutoff'])
        lines.append(f'| {row["sensor"]} | {"yes" if row["fit"] else "no"} | '
                     f'{row["heading_deg"]:.1f} | {row["range_cm"]:.1f} | {cutoff} | '
                     f'{row["rule_gait"]} |')
    lines += ['', f'Default gait (rule 12, when no fitted sensor detects): '
              f'{int(designs.rule_gait[0, NUM_SENSORS])}', '']
    return '\n'.join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--design', required=True, default=argparse.SUPPRESS,
                        help='design YAML to mount (a run\'s validated_design.yaml)')
    parser.add_argument('--out', required=True, default=argparse.SUPPRESS,
                        help='output path without extension: OUT.png and OUT.md are written')
    parser.add_argument('--sensor-base', default='params/sensor_base.yaml',
                        help='sensor base geometry YAML: where each sensor mounts')
    parser.add_argument('--calibration', default='params/light_calibration.yaml',
                        help='light calibration YAML, for the RCTIME cutoff of each light '
                             'sensor at its range')
    args = parse_arguments(parser, argv)
    try:
        designs = load_design(resolve(args.design))
        base = load_sensor_base(resolve(args.sensor_base))
        calibration = load_calibration(resolve(args.calibration))
        out = pathlib.Path(args.out)
        output_dir(out.parent)
    except ConfigError as error:
        cli_error(error)
    rows = sheet_rows(designs, base, calibration)
    design_path = pathlib.Path(args.design)
    title = design_path.stem
    if title in ('best_design', 'validated_design'):  # name it by its run folder
        title = f'{design_path.parent.name}/{title}'
    draw_sheet(designs, base, rows, out.with_suffix('.png'), title)
    out.with_suffix('.md').write_text(sheet_markdown(rows, designs, title))
    print(out.with_suffix('.png'))
    print(out.with_suffix('.md'))


if __name__ == '__main__':
    main()
