"""The workspace builds every package and installs every executable where `ros2 run`
looks (install/<pkg>/lib/<pkg>/<exe>, found through the ament index)."""

import os
import xml.etree.ElementTree as ET

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory
from catkin_pkg.package import parse_package

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

EXECUTABLES = {
    'auv_dynamics': ['plant'],
    'auv_path': ['path'],
    'auv_guidance': ['guidance'],
    'auv_controller': ['autopilot'],
    'auv_bag': ['recorder', 'replay'],
    'auv_bringup': ['enu_view', 'live_view'],
}
PACKAGES = ['auv_common', 'auv_dynamics', 'auv_path', 'auv_guidance', 'auv_controller',
            'auv_bag', 'auv_eval', 'auv_batch', 'auv_bringup']


@pytest.mark.parametrize('package', PACKAGES)
def test_package_found_by_ament_index(package):
    prefix = get_package_prefix(package)
    assert os.path.realpath(prefix) == os.path.realpath(os.path.join(REPO, 'install', package))
    marker = os.path.join(prefix, 'share', 'ament_index', 'resource_index', 'packages', package)
    assert os.path.isfile(marker)


@pytest.mark.parametrize('package', PACKAGES)
def test_package_xml_is_format_3_and_ament_python(package):
    path = os.path.join(REPO, 'src', package, 'package.xml')
    parsed = parse_package(path)  # catkin_pkg validates (e.g. the maintainer email)
    assert parsed.package_format == 3
    assert parsed.name == package
    build_type = ET.parse(path).getroot().find('export/build_type').text
    assert build_type == 'ament_python'


@pytest.mark.parametrize('package,exe', [(p, e) for p, es in EXECUTABLES.items() for e in es])
def test_executable_installed_where_ros2_run_looks(package, exe):
    path = os.path.join(get_package_prefix(package), 'lib', package, exe)
    assert os.path.isfile(path) and os.access(path, os.X_OK)


def test_config_installed_with_auv_common():
    config = os.path.join(get_package_share_directory('auv_common'), 'config')
    assert os.path.isfile(os.path.join(config, 'remus100.yaml'))


def test_launch_file_installed_where_ros2_launch_looks():
    path = os.path.join(get_package_share_directory('auv_bringup'), 'launch',
                        'path_following.launch.xml')
    assert os.path.isfile(path)
    assert ET.parse(path).getroot().tag == 'launch'
