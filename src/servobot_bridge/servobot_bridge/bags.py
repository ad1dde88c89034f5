"""
Reading and writing rosbag2 bags with the rosbags library (no rclpy here).

The recorder hands CDR bytes straight to the writer, without decoding; the bag
stores each type's full message definition, the servobot_msgs ones included,
so `ros2 bag`, Foxglove and any MCAP reader decode it.
"""

import dataclasses
import pathlib

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
_NO_TIME = QosTime(0, 0)
_INFINITE = QosTime(2147483647, 4294967295)


class BagError(RuntimeError):
    """A bag cannot be written or read; the message names the bag and the reason."""


def project_typestore():
    """Return the ROS 2 Jazzy type store plus every servobot_msgs message."""
    from ament_index_python.packages import get_package_share_directory
    store = get_typestore(Stores.ROS2_JAZZY)
    share = pathlib.Path(get_package_share_directory('servobot_msgs')) / 'msg'
    types = {}
    for path in sorted(share.glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'servobot_msgs/msg/{path.stem}'))
    store.register(types)
    return store


def qos_profile(reliable, transient_local, depth=1000):
    """Return a rosbags Qos record (what a bag stores as offered_qos_profiles)."""
    return Qos(QosHistory.KEEP_LAST, depth,
               QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               _INFINITE, _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False)


@dataclasses.dataclass
class _Topic:
    msgtype: str
    qos: list


class BagWriter:
    """
    A rosbag2 writer that can split into several bags by size or duration.

    Without splitting the bag is `path`; with it the parts are `path_0000`,
    `path_0001`, ... each a complete bag. flush() pushes buffered messages to
    the file, so a process killed without warning loses only what came after.
    """

    def __init__(self, path, storage='mcap', max_size_bytes=0, max_duration_ns=0,
                 typestore=None):
        if storage not in STORAGES:
            raise BagError(f'storage {storage!r} is not one of {", ".join(STORAGES)}')
        self.base = pathlib.Path(path)
        self.storage = storage
        self.splitting = bool(max_size_bytes or max_duration_ns)
        self.max_size_bytes = max_size_bytes
        self.max_duration_ns = max_duration_ns
        self.typestore = typestore or project_typestore()
        for existing in self._candidates():
            raise BagError(f'bag path {existing} exists already; choose another bag_path '
                           '(nothing was overwritten)')
        self.parts = []
        self.topics = {}
        self.writer = None
        self.connections = {}
        self.part_started_ns = None
        self.part_bytes = 0
        self.count = 0
        self._open_part()

    def _candidates(self):
        if self.base.exists():
            yield self.base
        for part in sorted(self.base.parent.glob(self.base.name + '_[0-9][0-9][0-9][0-9]')):
            yield part

    def _open_part(self):
        path = self.base if not self.splitting else \
            self.base.with_name(f'{self.base.name}_{len(self.parts):04d}')
        self.writer = Writer(path, version=8, storage_plugin=STORAGES[self.storage])
        self.writer.open()
        self.parts.append(path)
        self.connections = {}
        for topic, info in self.topics.items():
            self._connect(topic, info)
        self.part_started_ns = None
        self.part_bytes = 0

    def _connect(self, topic, info):
        self.connections[topic] = self.writer.add_connection(
            topic, info.msgtype, typestore=self.typestore, offered_qos_profiles=info.qos)

    def add_topic(self, topic, msgtype, reliable=True, transient_local=False):
        """Register a topic; raises BagError when its type has no known definition."""
        if msgtype not in self.typestore.fielddefs:
            raise BagError(f'topic {topic}: message type {msgtype!r} is unknown (not in ROS 2 '
                           'Jazzy\'s common interfaces nor servobot_msgs)')
        info = _Topic(msgtype, [qos_profile(reliable, transient_local)])
        self.topics[topic] = info
        self._connect(topic, info)

    def write(self, topic, timestamp_ns, data):
        if self.splitting and self.part_started_ns is not None and (
                (self.max_size_bytes and self.part_bytes >= self.max_size_bytes)
                or (self.max_duration_ns
                    and timestamp_ns - self.part_started_ns >= self.max_duration_ns)):
            self.writer.close()
            self._open_part()
        if self.part_started_ns is None:
            self.part_started_ns = timestamp_ns
        self.writer.write(self.connections[topic], timestamp_ns, data)
        self.part_bytes += len(data)
        self.count += 1

    def flush(self):
        """Write buffered messages to disk (the MCAP writer buffers a chunk in memory)."""
        storage = self.writer.storage
        if hasattr(storage, 'close_chunk') and storage.chunk.msgs:  # MCAP
            storage.close_chunk()
            storage.bio.flush()
        if hasattr(storage, 'conn'):  # SQLite3
            storage.conn.commit()

    def close(self):
        if self.writer is not None:
            self.writer.close()
            self.writer = None


def open_bag(path):
    """Open a bag for reading; BagError names the bag when it is missing or corrupt."""
    path = pathlib.Path(path)
    if not path.exists():
        raise BagError(f'bag {path} does not exist')
    try:
        reader = Reader(path)
        reader.open()
    except Exception as error:  # rosbags raises several types for damaged bags
        hint = ''
        if not (path / 'metadata.yaml').exists():
            hint = ' (no metadata.yaml: a recording killed without warning? run ' \
                   'bag_recover on it)'
        raise BagError(f'bag {path} cannot be read: {error}{hint}') from None
    return reader


def read_messages(reader, topics=None):
    """Yield (connection, timestamp_ns, raw CDR bytes) in time order; errors name the bag."""
    connections = [c for c in reader.connections if not topics or c.topic in topics]
    try:
        yield from reader.messages(connections=connections)
    except Exception as error:
        raise BagError(f'bag {reader.path} is corrupt: {error}') from None


def recover_bag(path, output, typestore=None):
    """
    Rebuild a complete bag from an MCAP recording cut short (no metadata.yaml, no footer).

    Every message of every complete chunk is kept; returns the number recovered.
    """
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    path = pathlib.Path(path)
    files = sorted(path.glob('*.mcap')) if path.is_dir() else [path]
    if not files:
        raise BagError(f'{path} holds no .mcap file to recover')
    schemas, channels, messages = {}, {}, []
    for file in files:
        with open(file, 'rb') as handle:
            try:
                for record in StreamReader(handle, skip_magic=False).records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        channels[record.id] = record
                    elif isinstance(record, Message):
                        messages.append(record)
            except Exception:  # the cut: a truncated record or chunk ends the scan
                pass
    writer = BagWriter(output, 'mcap', typestore=typestore)
    try:
        for channel in channels.values():
            writer.add_topic(channel.topic, schemas[channel.schema_id].name)
        for message in sorted(messages, key=lambda m: m.log_time):
            writer.write(channels[message.channel_id].topic, message.log_time, message.data)
    finally:
        writer.close()
    return len(messages)
