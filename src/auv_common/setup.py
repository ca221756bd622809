import glob
import os

from setuptools import find_packages, setup

package_name = 'auv_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # The project's parameter files (repository root config/) are installed here so that
        # every node finds its defaults with ament_index, as `ros2 run` needs.
        ('share/' + package_name + '/config',
         sorted(glob.glob(os.path.join('..', '..', 'config', '*.yaml')))),
        ('share/' + package_name + '/config/scenarios',
         sorted(glob.glob(os.path.join('..', '..', 'config', 'scenarios', '*.yaml')))),
        ('share/' + package_name + '/config/methods',
         sorted(glob.glob(os.path.join('..', '..', 'config', 'methods', '*.yaml')))),
        ('share/' + package_name + '/config/sweeps',
         sorted(glob.glob(os.path.join('..', '..', 'config', 'sweeps', '*.yaml')))),
        ('share/' + package_name + '/config/sensors',
         sorted(glob.glob(os.path.join('..', '..', 'config', 'sensors', '*.yaml')))),
        ('share/' + package_name + '/config/dds',
         sorted(glob.glob(os.path.join('..', '..', 'config', 'dds', '*.xml')))),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='REMUS path-following maintainers',
    maintainer_email='maintainers@remus-pathfollow.org',
    description=('Shared conventions of the REMUS-100 path-following stack: topic names, frames, '
                 'parameter files, vehicle parameters, message conversions.'),
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={'console_scripts': []},
)
