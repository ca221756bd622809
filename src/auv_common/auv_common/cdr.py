"""The lockstep inputs' messages read straight from their CDR bytes (pure Python, no ROS).

rclpy turns every message it takes into Python message objects, which costs more than
the node's own work for an input (about 60 us for a nav_msgs/Odometry on this machine,
three of them a step on the lockstep's critical path). The nodes subscribe their inputs
raw instead and read them here with `struct` at a tenth of that: a read-only view with
every field of the message, under the names and nesting of the rclpy message
(``msg.header.stamp.sec``, ``msg.pose.pose.position.x``, ``msg.name``...), so that the
readers of auv_common.ros_io take either.

The encoding is plain little-endian CDR (XCDR1), what ROS 2 middlewares send for these
types on this machine: a 4-byte encapsulation header (0x00 0x01), then the fields in
order, each aligned to its size counted from the end of that header; strings as a
uint32 length with the terminating NUL, sequences as a uint32 count then the elements
(no alignment before an empty one). Anything else raises ValueError (the caller,
auv_common.ros_io.wire_reader, hands other encapsulations to rclpy).
"""

import struct
from types import SimpleNamespace

ENCAPSULATIONS = {b'\x00\x01': '<'}  # CDR_LE -> struct's byte order


def clock_ns(data):
    """Nanoseconds of a serialized rosgraph_msgs/Clock (CDR: 4-byte encapsulation header,
    int32 sec, uint32 nanosec; either byte order)."""
    order = '<' if data[1] & 1 else '>'
    sec, nanosec = struct.unpack_from(order + 'iI', data, 4)
    return sec * 1_000_000_000 + nanosec


class _Cursor:
    """A position in one message's bytes."""

    __slots__ = ('data', 'pos', 'order')

    def __init__(self, data):
        if len(data) < 4:
            raise ValueError(f'CDR message of {len(data)} bytes: no encapsulation header')
        order = ENCAPSULATIONS.get(bytes(data[:2]))
        if order is None:
            raise ValueError(f'CDR encapsulation {bytes(data[:2]).hex()} is not plain CDR')
        self.data = data
        self.pos = 4
        self.order = order

    def _align(self, size):
        self.pos += -(self.pos - 4) % size

    def _unpack(self, fmt, size, count):
        self._align(size)
        try:
            values = struct.unpack_from(self.order + fmt, self.data, self.pos)
        except struct.error:
            raise ValueError(f'CDR message truncated at byte {self.pos} of '
                             f'{len(self.data)}') from None
        self.pos += size * count
        return values

    def uint32(self):
        return self._unpack('I', 4, 1)[0]

    def float64s(self, count):
        return self._unpack(f'{count}d', 8, count) if count else ()

    def string(self):
        length = self.uint32()
        end = self.pos + length
        if end > len(self.data):
            raise ValueError(f'CDR string of {length} bytes beyond the end of the message')
        text = bytes(self.data[self.pos:max(self.pos, end - 1)]).decode('utf-8')
        self.pos = end
        return text

    def header(self):
        sec, nanosec = self._unpack('iI', 4, 2)
        stamp = SimpleNamespace(sec=sec, nanosec=nanosec)
        return SimpleNamespace(stamp=stamp, frame_id=self.string())

    def vector3(self):
        x, y, z = self.float64s(3)
        return SimpleNamespace(x=x, y=y, z=z)

    def twist(self):
        return SimpleNamespace(linear=self.vector3(), angular=self.vector3())

    def float64_sequence(self):
        return list(self.float64s(self.uint32()))

    def strings(self):
        """A sequence of strings (inlined: a JointState's names are most of its bytes)."""
        count = self.uint32()
        data, pos, size = self.data, self.pos, len(self.data)
        unpack = struct.Struct(self.order + 'I').unpack_from
        names = []
        for _ in range(count):
            pos += -(pos - 4) % 4
            if pos + 4 > size:
                raise ValueError(f'CDR message truncated at byte {pos} of {size}')
            end = pos + 4 + unpack(data, pos)[0]
            if end > size:
                raise ValueError('CDR string beyond the end of the message')
            names.append(bytes(data[pos + 4:max(pos + 4, end - 1)]).decode('utf-8'))
            pos = end
        self.pos = pos
        return names


def header_stamp_ns(data):
    """The header stamp (ns) of any message that begins with a std_msgs/Header."""
    sec, nanosec = _Cursor(data)._unpack('iI', 4, 2)
    return sec * 1_000_000_000 + nanosec


def odometry(data):
    """nav_msgs/Odometry."""
    c = _Cursor(data)
    header = c.header()
    child_frame_id = c.string()
    x, y, z, qx, qy, qz, qw = c.float64s(7)
    pose = SimpleNamespace(
        pose=SimpleNamespace(position=SimpleNamespace(x=x, y=y, z=z),
                             orientation=SimpleNamespace(x=qx, y=qy, z=qz, w=qw)),
        covariance=c.float64s(36))
    twist = SimpleNamespace(twist=c.twist(), covariance=c.float64s(36))
    return SimpleNamespace(header=header, child_frame_id=child_frame_id, pose=pose,
                           twist=twist)


def twist_stamped(data):
    """geometry_msgs/TwistStamped."""
    c = _Cursor(data)
    return SimpleNamespace(header=c.header(), twist=c.twist())


def joint_state(data):
    """sensor_msgs/JointState."""
    c = _Cursor(data)
    header = c.header()
    name = c.strings()
    return SimpleNamespace(header=header, name=name, position=c.float64_sequence(),
                           velocity=c.float64_sequence(), effort=c.float64_sequence())


# ROS type name -> reader.
READERS = {'nav_msgs/msg/Odometry': odometry,
           'geometry_msgs/msg/TwistStamped': twist_stamped,
           'sensor_msgs/msg/JointState': joint_state}
