"""The TCPROS pieces of the raw subscriber: connection headers and message framing."""
import struct

from tycho_common.tcpros import decode_header, encode_header, split_messages


def test_header_round_trip():
    fields = {'callerid': '/fusion', 'topic': '/camera_0/epuck_3/odom', 'md5sum': 'cd5e73d190d741a2f92e81eda573aca7',
              'type': 'nav_msgs/Odometry', 'tcp_nodelay': '1'}
    data = encode_header(fields)
    (length,) = struct.unpack_from('<I', data)
    assert length == len(data) - 4
    assert decode_header(data[4:]) == fields


def test_messages_split_across_reads():
    stream = b''.join(struct.pack('<I', len(p)) + p for p in (b'abc', b'', b'0123456789'))
    got, rest = [], b''
    for k in range(0, len(stream), 5):           # arrives in 5-byte pieces
        messages, rest = split_messages(rest + stream[k:k + 5])
        got += messages
    assert got == [b'abc', b'', b'0123456789'] and rest == b''
    messages, rest = split_messages(stream[:9])
    assert messages == [b'abc'] and rest == stream[7:9]
