"""The guidance node started with -p law:=projected_ilos runs the projected ILOS: its
reference and internals equal the core law stepped directly on the same instants."""

import numpy as np
from sensor_msgs.msg import JointState

from auv_common import interfaces
from auv_common.ros_io import qos_for, read_named_vector
from auv_guidance.laws import make_guidance
from auv_guidance.kinematic_loop import default_parameters
from auv_guidance.projected_ilos import ProjectedILOS
from test_guidance_node import (PERIOD, expected_step, guidance_inputs_publishers, instant,
                                send_guidance_instant)


def test_node_runs_the_projected_ilos(launcher, ros_node):
    proc = launcher.start('auv_guidance', 'guidance', name='guidance_projected',
                          parameters={'law': 'projected_ilos'})
    node = ros_node
    ns = interfaces.NAMESPACE + '/'
    pubs = guidance_inputs_publishers(node, ns)
    references, internals = [], []
    node.create_subscription(JointState, ns + interfaces.REFERENCE.name, references.append,
                             qos_for(interfaces.REFERENCE))
    node.create_subscription(JointState, ns + interfaces.GUIDANCE_INTERNALS.name,
                             internals.append, qos_for(interfaces.GUIDANCE_INTERNALS))
    assert node.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
                           and node.count_publishers(ns + interfaces.REFERENCE.name) > 0,
                           timeout=60.0), f'guidance did not come up: {proc.describe_exit()}'
    # t_0 until the node answers: its publishers then reach our subscriptions (that we see
    # them does not promise it); the first instant below is a re-send: the same outputs.
    assert node.until_answered(lambda: send_guidance_instant(pubs, 0),
                               lambda: references and internals, period=5.0), \
        f'no answer: {proc.describe_exit()}'
    for received in (references, internals):
        received.clear()
    core = make_guidance('projected_ilos', default_parameters())
    assert isinstance(core, ProjectedILOS)
    for k in range(5):
        eta, nu, nu_r, target = instant(k)
        count = len(references)
        send_guidance_instant(pubs, k)
        assert node.spin_until(lambda: len(references) > count and len(internals) > count,
                               timeout=10.0), f'no reference for instant {k}'
        want = expected_step(core, k, eta, nu, target, 0.0 if k == 0 else PERIOD)
        values, rates = read_named_vector(references[-1], interfaces.REFERENCE_FIELDS)
        np.testing.assert_allclose(values, want.reference.values(), rtol=0, atol=1e-9)
        np.testing.assert_allclose(rates, want.reference.rates(), rtol=0, atol=1e-9)
        values, rates = read_named_vector(internals[-1], ProjectedILOS.INTERNAL_FIELDS)
        np.testing.assert_allclose(values, want.internals, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rates, want.internal_rates, rtol=0, atol=1e-9)
    # The estimates moved (the Euler advance was compared too) and adapt at a share of
    # the gain in (0, 1]: no switch at 0.
    assert abs(want.internals[0]) > 1e-6 and abs(want.internals[1]) > 1e-6
    assert 0.0 < want.internals[2] <= 1.0 and 0.0 < want.internals[3] <= 1.0
    assert proc.poll() is None
