import glob
import os
import sys

from setuptools import find_packages, setup

# The nodes' executables handle Ctrl-C from their first line (docs/graph.md).
from auv_common.entry_script import node_scripts

package_name = 'auv_bringup'


def resolved_scenarios():
    """The shipped scenarios resolved by the scenario loader (auv_bringup.scenario
    resolve_shipped; no `extends`: rcl reads them as they are), written at build time
    into resolved/scenarios of the working folder (colcon's build folder; colcon also
    runs this file in the source folder to read it: git-ignored there) and installed as
    share/auv_bringup/scenarios/*.yaml."""
    sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
    from auv_bringup.scenario import resolve_shipped  # noqa: PLC0415 (after sys.path)
    return [os.path.relpath(p) for p in resolve_shipped(os.path.join('resolved', 'scenarios'))]


setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', sorted(glob.glob('launch/*.launch.xml')
                                                   + glob.glob('launch/*.launch.py'))),
        ('share/' + package_name + '/scenarios', resolved_scenarios()),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='REMUS path-following maintainers',
    maintainer_email='maintainers@remus-pathfollow.org',
    description=('Starts the REMUS-100 path-following graph: its launch description, the runner, '
                 'the scenario files, the ENU view, the live view.'),
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    cmdclass=node_scripts('enu_view', 'live_view'),
    entry_points={'console_scripts': [
        'enu_view = auv_bringup.enu_view_node:main',
        'live_view = auv_bringup.live_view_node:main',
        'scenario = auv_bringup.scenario:main',
    ]},
)
