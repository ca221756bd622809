"""The input side of a node on the graph's lockstep protocol (the ROS shell around
auv_common.sync.StampSync), shared by the path, guidance and autopilot nodes.

Each input is a subscription whose messages a reader turns into core values (ValueError
for a bad message: logged, not used). When the inputs of a new instant t_k are matched
(all stamped t_k in ``exact`` mode), `compute(stamp_ns, dt, values)` runs once, with
dt = t_k - t_{k-1} (0 on the first instant), and returns the instant's outputs as
(publisher, message) pairs, which are published. A message not newer than the last
instant is not computed again; if it is the trigger of that same instant (the plant
re-sends t_0 until the graph answers) the last outputs are published again, so that an
output sent before its subscriber was discovered is not lost for good.
"""

from auv_common.ros_io import qos_for, stamp_to_ns
from auv_common.sync import StampSync


class LockstepInputs:
    """Subscribes a node's inputs and runs its computation once per instant."""

    def __init__(self, node, inputs, trigger, mode, compute):
        """`inputs`: sequence of (name, topic, message class, reader) with `topic` an
        auv_common.interfaces.Topic; `compute(stamp_ns, dt, values)` returns a list of
        (publisher, message), or None when the instant could not be computed."""
        self.node = node
        self.sync = StampSync(tuple(name for name, *_ in inputs), trigger, mode)
        self.compute = compute
        self.last_ns = None        # last instant computed
        self.last_outputs = []
        for name, topic, msg_type, reader in inputs:
            node.create_subscription(
                msg_type, topic.name,
                lambda msg, name=name, reader=reader: self.on_message(name, msg, reader),
                qos_for(topic))

    def on_message(self, name, msg, reader):
        stamp_ns = stamp_to_ns(msg.header.stamp)
        done = self.sync.last_done_ns
        if done is not None and stamp_ns <= done:
            if name == self.sync.trigger and stamp_ns == done:
                self.publish(self.last_outputs)
            return
        try:
            value = reader(msg)
        except ValueError as error:
            self.node.get_logger().error(f'{name} stamped {stamp_ns} ns rejected: {error}')
            return
        ready = self.sync.put(name, stamp_ns, value)
        if ready is None:
            return
        stamp_ns, values = ready
        dt = 0.0 if self.last_ns is None else (stamp_ns - self.last_ns) * 1e-9
        try:
            outputs = self.compute(stamp_ns, dt, values)
        except ValueError as error:
            self.node.get_logger().error(f'instant {stamp_ns} ns not computed: {error}')
            return
        if outputs is None:
            return
        self.last_ns = stamp_ns
        self.last_outputs = outputs
        self.publish(outputs)

    @staticmethod
    def publish(outputs):
        for publisher, msg in outputs:
            publisher.publish(msg)
