"""ament_python package aiauv_control; executables are installed to
lib/aiauv_control (see setup.cfg)."""
from glob import glob

from setuptools import find_packages, setup

package_name = 'aiauv_control'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/gains', glob('config/gains/*.yaml')),
        ('share/' + package_name + '/config/laws', glob('config/laws/*.yaml')),
        ('share/' + package_name + '/config/scenarios', glob('config/scenarios/*.yaml')),
        ('share/' + package_name + '/config/sweeps', glob('config/sweeps/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='AIAUV maintainers',
    maintainer_email='aiauv@example.org',
    description=('GSTA trajectory-tracking laws (Sec. III), reference trajectories and scenarios, '
                 'the one-process closed loop.'),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'trajectory = aiauv_control.trajectory_node:main',
            'gsta_controller = aiauv_control.gsta_controller_node:main',
        ],
    },
)
