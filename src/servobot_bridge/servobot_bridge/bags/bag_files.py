"""
Reading and writing rosbag2 bags with the rosbags library (no rclpy here).

The recorder hands CDR bytes straight to the writer, without decoding; the bag
stores each type's full message definition, the servobot_msgs ones included,
so `ros2 bag`, Foxglove and any MCAP reader decode it. Every MCAP chunk
carries the CRC of its contents (rosbags writes none; BagWriter adds it), and
check_mcap() finds damaged chunks with what they held, so that no reader loses
data without saying so.
"""

from __future__ import annotations

import collections
from collections.abc import Collection, Iterable, Iterator, Sequence
import dataclasses
import io
import pathlib
import struct
from typing import TYPE_CHECKING
import zlib

from rosbags.interfaces import (Connection, Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg, get_typestore, Stores

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
_NO_TIME = QosTime(0, 0)
_INFINITE = QosTime(2147483647, 4294967295)


class BagError(RuntimeError):
    """A bag cannot be written or read; the message names the bag and the reason."""


class BagExistsError(BagError):
    """A bag to write is there already: each command says which of its options to change."""


def project_typestore() -> Typestore:
    """Return the ROS 2 Jazzy type store plus every servobot_msgs message."""
    from ament_index_python.packages import get_package_share_directory
    store = get_typestore(Stores.ROS2_JAZZY)
    share = pathlib.Path(get_package_share_directory('servobot_msgs')) / 'msg'
    types = {}
    for path in sorted(share.glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'servobot_msgs/msg/{path.stem}'))
    store.register(types)
    return store


def qos_profile(reliable: bool, transient_local: bool, depth: int = 1000) -> Qos:
    """Return a rosbags Qos record (what a bag stores as offered_qos_profiles)."""
    return Qos(QosHistory.KEEP_LAST, depth,
               QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               _INFINITE, _INFINITE, QosLiveliness.AUTOMATIC, _INFINITE, False)


@dataclasses.dataclass
class DamagedChunk:
    """An MCAP chunk whose CRC (or structure) is bad: what it held is lost."""

    file: pathlib.Path
    start_ns: int
    end_ns: int
    reason: str
    lost: dict = dataclasses.field(default_factory=dict)  # topic: messages (None: unknown)

    def describe(self, origin_ns: int) -> str:
        """One line: file, time range (s from origin_ns), topics and messages lost."""
        topics = ', '.join(f'{topic} {"?" if count is None else count} messages'
                           for topic, count in sorted(self.lost.items())) or 'unknown topics'
        return (f'{self.file.name}: damaged chunk ({self.reason}), '
                f'{(self.start_ns - origin_ns) / 1e9:.3f}-{(self.end_ns - origin_ns) / 1e9:.3f}'
                f' s into the bag: lost {topics}')


def _chunk_problem(chunk):
    """Return why an mcap Chunk record is unusable, or None when its contents check out."""
    from mcap.stream_reader import get_chunk_data_stream
    try:
        _, size = get_chunk_data_stream(chunk, validate_crc=True)
    except Exception as error:  # a CRC mismatch, or compressed data that does not expand
        return 'CRC mismatch' if type(error).__name__ == 'CRCValidationError' else \
            f'unreadable: {error}'
    if size != chunk.uncompressed_size:
        return f'{size} bytes where the header says {chunk.uncompressed_size}'
    return None


def _records(data):
    """Yield the records of a byte string holding whole MCAP records."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk, MessageIndex
    stream = ReadDataStream(io.BytesIO(data))
    readers = {0x06: Chunk.read, 0x07: MessageIndex.read}
    while stream.count < len(data):
        opcode, length = stream.read1(), stream.read8()
        if opcode in readers:
            yield readers[opcode](stream)
        else:
            stream.read(length)


def check_mcap(path: pathlib.Path) -> list:
    """
    Return the damaged chunks of a complete MCAP file (one with its summary section).

    Each chunk the summary indexes is read and its CRC checked; the message
    index records after a damaged chunk say how many messages of which topic
    it held. Chunks written without a CRC (0) cannot be checked.
    """
    from mcap.reader import make_reader
    path = pathlib.Path(path)
    damaged = []
    with open(path, 'rb') as handle:
        try:
            summary = make_reader(handle).get_summary()
        except Exception as error:
            raise BagError(f'{path} has no readable MCAP summary ({error}); run bag_recover '
                           'on it') from None
        if summary is None:
            raise BagError(f'{path} has no MCAP summary; run bag_recover on it')
        topics = {cid: channel.topic for cid, channel in summary.channels.items()}
        for index in summary.chunk_indexes:
            handle.seek(index.chunk_start_offset)
            try:
                chunk = next(_records(handle.read(index.chunk_length)))
                reason = _chunk_problem(chunk)
            except Exception as error:  # the chunk's own header is damaged
                reason = f'unreadable: {error}'
            if reason is None:
                continue
            lost: dict = {topics.get(cid, f'channel {cid}'): None
                          for cid in index.message_index_offsets}
            try:
                for record in _records(handle.read(index.message_index_length)):
                    lost[topics.get(record.channel_id, f'channel {record.channel_id}')] = \
                        len(record.records)
            except Exception:  # the index is damaged too: counts stay unknown
                pass
            damaged.append(DamagedChunk(path, index.message_start_time,
                                        index.message_end_time, reason, lost))
    return damaged


def check_bag(reader: Reader) -> list:
    """Return the damaged chunks of an open bag (MCAP storage; SQLite3 has no chunks)."""
    return [chunk for path in sorted(pathlib.Path(str(reader.path)).glob('*.mcap'))
            for chunk in check_mcap(path)]


def _patch_chunk_crcs(storage):
    """Make a rosbags MCAP writer store each chunk's CRC, which it writes as 0 (none)."""
    close_chunk = storage.close_chunk
    crc_offset = 1 + 8 + 24  # opcode, record length, start, end and uncompressed size

    def close_chunk_with_crc():
        crc = zlib.crc32(storage.chunk.bio.getvalue())
        start = storage.bio.tell()
        close_chunk()
        end = storage.bio.tell()
        storage.bio.seek(start + crc_offset)
        storage.bio.write(struct.pack('<I', crc))
        storage.bio.seek(end)

    storage.close_chunk = close_chunk_with_crc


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
            raise BagExistsError(f'bag path {existing} exists already (nothing was '
                                 'overwritten)')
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
        try:
            self.writer = Writer(path, version=8, storage_plugin=STORAGES[self.storage])
            self.writer.open()
        except Exception as error:  # rosbags raises WriterError or OSError
            self.writer = None
            raise BagError(f'bag path {path} cannot be created: {error}') from None
        if hasattr(self.writer.storage, 'close_chunk'):  # MCAP
            _patch_chunk_crcs(self.writer.storage)
        self.parts.append(path)
        self.connections = {}
        for topic, info in self.topics.items():
            self._connect(topic, info)
        self.part_started_ns = None
        self.part_bytes = 0

    def _connect(self, topic, info):
        self.connections[topic] = self.writer.add_connection(
            topic, info.msgtype, typestore=self.typestore, offered_qos_profiles=info.qos)

    def add_topic(self, topic: str, msgtype: str, reliable: bool = True,
                  transient_local: bool = False, qos: Sequence[Qos] | None = None) -> None:
        """
        Register a topic; raises BagError when its type has no known definition.

        qos: the offered QoS profiles to store (rosbags Qos records), instead
        of the one that reliable and transient_local describe.
        """
        if msgtype not in self.typestore.fielddefs:
            raise BagError(f'topic {topic}: message type {msgtype!r} is unknown (not in ROS 2 '
                           'Jazzy\'s common interfaces nor servobot_msgs)')
        info = _Topic(msgtype, list(qos) if qos else [qos_profile(reliable, transient_local)])
        self.topics[topic] = info
        self._connect(topic, info)

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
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

    def flush(self) -> None:
        """Write buffered messages to disk (the MCAP writer buffers a chunk in memory)."""
        storage = self.writer.storage
        if hasattr(storage, 'close_chunk') and storage.chunk.msgs:  # MCAP
            storage.close_chunk()
            storage.bio.flush()
        if hasattr(storage, 'conn'):  # SQLite3
            storage.conn.commit()

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            self.writer = None


def open_bag(path: str | pathlib.Path) -> Reader:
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


def read_messages(reader: Reader, topics: Collection[str] | None = None,
                  skip: Iterable[DamagedChunk] = ()) -> Iterator[tuple[Connection, int, bytes]]:
    """
    Yield (connection, timestamp_ns, raw CDR bytes) in time order; errors name the bag.

    topics: only these (none of them recorded: nothing); None or empty: every topic.

    skip: damaged chunks (check_bag) whose time ranges are left out.
    """
    connections = [c for c in reader.connections if not topics or c.topic in topics]
    if topics and not connections:
        return  # rosbags reads every topic when given no connections
    windows: list[tuple[int | None, int | None]] = []
    start = None
    for chunk in sorted(skip, key=lambda c: c.start_ns):
        windows.append((start, chunk.start_ns))
        start = chunk.end_ns + 1
    windows.append((start, None))
    try:
        for start, stop in windows:
            yield from reader.messages(connections=connections, start=start, stop=stop)
    except Exception as error:
        raise BagError(f'bag {reader.path} is corrupt: {error}') from None


def _scan_recording(file, schemas, channels, messages):
    """
    Collect the records of an MCAP file that may be cut short; return its damaged chunks.

    The scan ends at the cut (a truncated record) or at a chunk header too
    damaged to find the next record.
    """
    from mcap.records import Channel, Chunk, Message, MessageIndex, Schema
    from mcap.stream_reader import breakup_chunk, StreamReader
    damaged, last = [], None
    with open(file, 'rb') as handle:
        try:
            for record in StreamReader(handle, skip_magic=False, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    last = None
                    reason = _chunk_problem(record)
                    if reason:
                        last = DamagedChunk(pathlib.Path(file), record.message_start_time,
                                            record.message_end_time, reason,
                                            collections.Counter())
                        damaged.append(last)
                        continue
                    inner = breakup_chunk(record)
                else:
                    inner = [record]
                for item in inner:
                    if isinstance(item, Schema):
                        schemas[item.id] = item
                    elif isinstance(item, Channel):
                        channels[item.id] = item
                    elif isinstance(item, Message):
                        messages.append(item)
                    elif isinstance(item, MessageIndex) and last is not None:
                        last.lost[item.channel_id] += len(item.records)
        except Exception:  # the cut: a truncated record or chunk ends the scan
            pass
    return damaged


def recover_bag(path: str | pathlib.Path, output: str | pathlib.Path,
                typestore: Typestore | None = None) -> tuple[int, list[DamagedChunk]]:
    """
    Rebuild a complete bag from an MCAP recording cut short (no metadata.yaml, no footer).

    Every message of every intact chunk is kept, each topic with the QoS it was
    recorded with. Returns (messages recovered, damaged chunks).
    """
    from rosbags.rosbag2.metadata import parse_qos
    path = pathlib.Path(path)
    if not path.exists():
        raise BagError(f'{path} does not exist')
    files = sorted(path.glob('*.mcap')) if path.is_dir() else [path]
    if not files:
        raise BagError(f'{path} holds no .mcap file to recover')
    schemas: dict = {}
    channels: dict = {}
    messages: list = []
    damaged: list[DamagedChunk] = []
    for file in files:
        damaged += _scan_recording(file, schemas, channels, messages)
    for chunk in damaged:
        chunk.lost = {channels[cid].topic if cid in channels else f'channel {cid}': count
                      for cid, count in chunk.lost.items()}
    writer = BagWriter(output, 'mcap', typestore=typestore)
    try:
        for channel in channels.values():
            try:
                qos = parse_qos(channel.metadata.get('offered_qos_profiles', ''))
            except Exception:  # unreadable metadata: the default (reliable, volatile)
                qos = None
            writer.add_topic(channel.topic, schemas[channel.schema_id].name, qos=qos)
        for message in sorted(messages, key=lambda m: m.log_time):
            writer.write(channels[message.channel_id].topic, message.log_time, message.data)
    finally:
        writer.close()
    return len(messages), damaged
