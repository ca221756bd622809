from setuptools import find_packages, setup

# The nodes' executables handle Ctrl-C from their first line (docs/graph.md).
from auv_common.entry_script import node_scripts

package_name = 'auv_bag'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='REMUS path-following maintainers',
    maintainer_email='maintainers@remus-pathfollow.org',
    description=('Records the graph to rosbag2 (MCAP) bags, reads them back, replays and '
                 'reindexes them.'),
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    cmdclass=node_scripts('recorder', 'replay'),
    entry_points={'console_scripts': [
        'recorder = auv_bag.recorder_node:main',
        'replay = auv_bag.replay_node:main',
    ]},
)
