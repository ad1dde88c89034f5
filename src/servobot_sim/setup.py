import glob

from setuptools import find_packages, setup

package_name = 'servobot_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # The workspace's params/ (one copy, at the repository root): the files this
        # package owns, so nodes find them through the ament index from any directory.
        ('share/' + package_name + '/params',
         ['../../params/gaits.yaml', '../../params/sensor_base.yaml']),
        ('share/' + package_name + '/params/environments',
         glob.glob('../../params/environments/*.yaml')),
        ('share/' + package_name + '/params/designs', glob.glob('../../params/designs/*.yaml')),
        # The seeded family of random arenas (make_arenas), in its two folders.
        *[('share/' + package_name + '/params/environments/' + family,
           glob.glob('../../params/environments/' + family + '/*.yaml'))
          for family in ('family', 'family_held_out')],
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ServoBot maintainers',
    maintainer_email='maintainers@servobot.dev',
    description=(
        'ServoBot simulator: arena, gaits, sensors, batch evaluation; '
        'worker, simulator and controller nodes.'),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'worker = servobot_sim.node_commands:worker',
            'simulator = servobot_sim.node_commands:simulator',
            'controller = servobot_sim.node_commands:controller',
            'bench_sim = servobot_sim.bench_sim:main',
            'bench_lockstep = servobot_sim.bench_lockstep:main',
            'plot_environments = servobot_sim.plotting:main',
            'make_arenas = servobot_sim.make_arenas:main',
        ],
    },
)
