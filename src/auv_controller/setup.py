from setuptools import find_packages, setup

# The nodes' executables handle Ctrl-C from their first line (docs/graph.md).
from auv_common.entry_script import node_scripts

package_name = 'auv_controller'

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
    description=('Backstepping adaptive sliding-mode autopilot (BASMC), the PID baseline and the '
                 'actuator mapping.'),
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    cmdclass=node_scripts('autopilot'),
    entry_points={'console_scripts': ['autopilot = auv_controller.autopilot_node:main']},
)
