from setuptools import find_packages, setup

package_name = 'servobot_bridge'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # The workspace's params/ (one copy, at the repository root): the files this
        # package owns, so nodes find them through the ament index from any directory.
        ('share/' + package_name + '/params', ['../../params/light_calibration.yaml']),
        ('share/' + package_name + '/docs', ['docs/protocol.md']),
        ('share/' + package_name + '/firmware', ['firmware/servobot.bs2']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='ServoBot maintainers',
    maintainer_email='maintainers@servobot.dev',
    description=(
        'Bridge from the ServoBot topics to the robot\'s Basic Stamp II over serial.'),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'bridge = servobot_bridge.node_commands:bridge',
            'bs2_emulator = servobot_bridge.robot.emulator.bs2_emulator:main',
            'mounting_sheet = servobot_bridge.robot.mounting_sheet:main',
            'recorder = servobot_bridge.node_commands:recorder',
            'player = servobot_bridge.node_commands:player',
            'bag_recover = servobot_bridge.bags.recover:recover_main',
            'bench_recorder = servobot_bridge.bags.bench_recorder:main',
            'gait_trial = servobot_bridge.node_commands:gait_trial',
            'fit_gaits = servobot_bridge.robot.fit_gaits:main',
            'calibrate_lights = servobot_bridge.robot.calibrate_lights:main',
            'bench_bridge = servobot_bridge.robot.bench_bridge:main',
        ],
    },
)
