from setuptools import find_packages, setup

package_name = 'auv_batch'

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
    description=('Batch runs, Monte Carlo sweeps and the scenario matrix of the path-following '
                 'cores, without ROS.'),
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
)
