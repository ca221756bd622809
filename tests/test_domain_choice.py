"""A run takes the user's ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE when they are
set (auto and LOCALHOST only when asked or unset), and its first line says which
(auv_bringup.isolation.domain_choice, discovery_choice)."""

import os
import subprocess
import sys

import pytest
import yaml

from auv_bringup import isolation
from auv_bringup.launcher import ros_environment
from domains import domain_block, domain_for

DEFAULTED = isolation.DISCOVERY_DEFAULTED_ENV


@pytest.mark.parametrize('option, environ, expected', [
    (None, {}, ('auto', 'auto')),
    (None, {'ROS_DOMAIN_ID': ''}, ('auto', 'auto')),
    (None, {'ROS_DOMAIN_ID': '7'}, (7, 'from ROS_DOMAIN_ID')),
    (None, {'ROS_DOMAIN_ID': ' 0 '}, (0, 'from ROS_DOMAIN_ID')),
    ('3', {'ROS_DOMAIN_ID': '7'}, (3, '--domain-id')),
    ('auto', {'ROS_DOMAIN_ID': '7'}, ('auto', 'auto')),
])
def test_the_domain_comes_from_the_option_then_the_environment(option, environ, expected):
    assert isolation.domain_choice(option, environ) == expected


@pytest.mark.parametrize('value', ['x', '300', '-1', '1.5'])
def test_a_bad_environment_domain_is_refused_naming_it(value):
    with pytest.raises(isolation.Refused) as error:
        isolation.domain_choice(None, {'ROS_DOMAIN_ID': value})
    assert str(error.value) == (f'ROS_DOMAIN_ID (environment): expected an integer in '
                                f'0..232 on Linux, got {value!r}; unset it, or pass --domain-id')


@pytest.mark.parametrize('environ, expected', [
    ({}, ('LOCALHOST', 'default')),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'},
     ('SUBNET', 'from ROS_AUTOMATIC_DISCOVERY_RANGE')),
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'localhost'},
     ('LOCALHOST', 'from ROS_AUTOMATIC_DISCOVERY_RANGE')),
    # scripts/env.sh's own default is not the user's choice ...
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST', DEFAULTED: 'LOCALHOST'},
     ('LOCALHOST', 'default')),
    # ... but a range exported after sourcing it is.
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', DEFAULTED: 'LOCALHOST'},
     ('SUBNET', 'from ROS_AUTOMATIC_DISCOVERY_RANGE')),
])
def test_the_discovery_range_is_the_users_when_set(environ, expected):
    assert isolation.discovery_choice(environ) == expected


def test_the_graph_gets_the_chosen_range():
    env = ros_environment(12, base={'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'},
                          discovery='SUBNET')
    assert env['ROS_DOMAIN_ID'] == '12' and env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SUBNET'
    assert ros_environment(12, base={})['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'


def write_scenario(tmp_path, name):
    path = tmp_path / f'{name}.yaml'
    path.write_text(yaml.safe_dump({'runner': {'ros__parameters': {
        'name': name, 'duration': 2.0, 'record': False}}}))
    return path


def run(tmp_path, name, env, *args):
    """The runner on a 2 s scenario without --domain-id unless in `args`."""
    return subprocess.run([sys.executable, '-m', 'auv_bringup.run',
                           str(write_scenario(tmp_path, name)), '--out', str(tmp_path / 'out'),
                           *args], env=env, stdin=subprocess.DEVNULL, capture_output=True,
                          text=True, timeout=180)


@pytest.mark.parametrize('variable, value, expected', [
    ('ROS_DOMAIN_ID', 'seven', "error: ROS_DOMAIN_ID (environment): expected an integer "
     "in 0..232 on Linux, got 'seven'; unset it, or pass --domain-id"),
    ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LAN', "error: ROS_AUTOMATIC_DISCOVERY_RANGE "
     "(environment): expected one of OFF, LOCALHOST, SUBNET, SYSTEM_DEFAULT, got 'LAN'"),
])
def test_a_bad_environment_refuses_the_run_in_one_line(tmp_path, variable, value, expected):
    env = dict(os.environ, **{variable: value})
    done = run(tmp_path, 'bad_env', env)
    assert done.returncode == 2 and done.stderr.splitlines() == [expected], done.stderr
    assert not (tmp_path / 'out').exists()


def test_a_run_takes_the_users_domain_and_range_and_says_so(tmp_path):
    domain = domain_for('domain-choice-user')
    env = dict(ros_environment(domain, log_dir=tmp_path / 'ros-log'))
    env.pop(DEFAULTED, None)   # LOCALHOST as if the user had exported it
    done = run(tmp_path, 'user_domain', env)
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.splitlines()[0] == (
        f'user_domain: ROS_DOMAIN_ID {domain} (from ROS_DOMAIN_ID), '
        'ROS_AUTOMATIC_DISCOVERY_RANGE LOCALHOST (from ROS_AUTOMATIC_DISCOVERY_RANGE), '
        f'output {tmp_path / "out" / "user_domain"}'), done.stdout


def test_auto_and_the_default_range_say_so(tmp_path):
    base = domain_block('domain-choice-auto', 2)
    env = dict(ros_environment(base, log_dir=tmp_path / 'ros-log'), **{DEFAULTED: 'LOCALHOST'})
    done = run(tmp_path, 'auto_domain', env, '--domain-id', 'auto', '--domain-range',
               f'{base}:2')
    assert done.returncode == 0, done.stdout + done.stderr
    first = done.stdout.splitlines()[0]
    assert first.startswith('auto_domain: ROS_DOMAIN_ID ') and first.endswith(
        ' (auto), ROS_AUTOMATIC_DISCOVERY_RANGE LOCALHOST (default), '
        f'output {tmp_path / "out" / "auto_domain"}'), first
    assert int(first.split()[2]) in (base, base + 1)
