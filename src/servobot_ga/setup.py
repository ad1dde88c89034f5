from setuptools import find_packages, setup

package_name = 'servobot_ga'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # The workspace's params/ (one copy, at the repository root): the files this
        # package owns, so nodes find them through the ament index from any directory.
        ('share/' + package_name + '/params', ['../../params/evolve.yaml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ServoBot maintainers',
    maintainer_email='maintainers@servobot.dev',
    description=(
        'Genetic algorithm co-evolving ServoBot sensor morphology and control; '
        'coordinator node.'),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'coordinator = servobot_ga.node_commands:coordinator',
            'bench_dispatch = servobot_ga.bench_dispatch:main',
            'bench_stack = servobot_ga.bench_stack:main',
            'bench_unequal = servobot_ga.bench_stack:unequal_main',
            'bench_roundtrip = servobot_ga.bench_roundtrip:main',
            'assess = servobot_ga.lab.assess:main',
            'experiment = servobot_ga.lab.experiment_command:main',
            'bag_plots = servobot_ga.lab.bag_plots:main',
        ],
    },
)
