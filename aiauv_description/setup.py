"""ament_python package aiauv_description; executables are installed to
lib/aiauv_description (see setup.cfg)."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'aiauv_description'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.json')),
        ('share/' + package_name + '/config/fastdds', glob('config/fastdds/*.xml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='AIAUV maintainers',
    maintainer_email='aiauv@example.org',
    description=('Eelume-like AIAUV description: vehicle data (Table I), URDF, Pinocchio model, '
                 'M(q), T(q), rotations, message conversions, MCAP recorder and replayer.'),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'recorder = aiauv_description.recording.recorder_node:main',
            'replayer = aiauv_description.recording.replay_node:main',
            'urdf_generator = aiauv_description.urdf:main',
            'visualizer = aiauv_description.visualization.visualizer_node:main',
        ],
    },
)
