"""A rosbag2 (Jazzy) MCAP bag written so that a kill at any moment loses at most the last chunk.

Layout of the file, as the MCAP specification allows it and rosbag2's MCAP storage reads it:
header; each schema and channel as a top-level record as soon as it is added (so an unfinished
file still names every topic it holds); messages in uncompressed chunks, each followed by its
message-index records; at ``close`` the data-end record, the summary (schemas, channels,
statistics, chunk indexes, metadata index), summary offsets and footer. A chunk is closed, and
the file flushed to the operating system, when it holds ``chunk_bytes`` or its first message is
``chunk_age_s`` old (``BagWriter.tick`` checks the age when no message comes): a process killed
by SIGKILL leaves everything up to the last closed chunk in the file, and ``recovery.recover_bag``
appends the summary the writer could not.

Channel metadata as rosbag2 Jazzy writes it: ``offered_qos_profiles`` (the publishers' QoS as a
YAML string) and ``topic_type_hash`` (RIHS01). Messages are written as the bytes they arrived
as; nothing here parses them.
"""
from __future__ import annotations

import os
import struct
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (Channel, ChunkIndex, DataEnd, Footer, Header, Metadata, MetadataIndex, MessageIndex,
                          Schema, Statistics, SummaryOffset)

MAGIC = b'\x89MCAP0\r\n'
PROFILE = 'ros2'
LIBRARY = 'ffr_bag recorder (mcap records)'
ROS_DISTRO = 'jazzy'
METADATA_VERSION = 9
# A chunk closes at this age of its first message, s: with the recorder's spin slice (0.05 s)
# and a write, a kill loses at most about 0.3 s of messages (the issue allows one second).
CHUNK_AGE_S = 0.25
CHUNK_BYTES = 1 << 20

_MESSAGE_HEAD = struct.Struct('<BQHIQQ')  # opcode, record length, channel id, sequence, log time, publish time
_MESSAGE_FIELDS_BYTES = 2 + 4 + 8 + 8
_RECORD_HEAD = struct.Struct('<BQ')


def record_bytes(record: Any) -> bytes:
    """The serialized bytes of one ``mcap.records`` record."""
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


def chunk_record(records: bytes, start_ns: int, end_ns: int) -> bytes:
    """A Chunk record holding `records` uncompressed (message times `start_ns`..`end_ns`)."""
    body = struct.pack('<QQQI', start_ns, end_ns, len(records), zlib.crc32(records)) + struct.pack('<I', 0) \
        + struct.pack('<Q', len(records))
    return _RECORD_HEAD.pack(Opcode.CHUNK, len(body) + len(records)) + body + records


@dataclass
class BagChannel:
    """One topic of a bag: its MCAP channel and what the summary and metadata.yaml say of it."""

    id: int
    topic: str
    msgtype: str
    schema_id: int
    offered_qos: list[dict[str, Any]]
    type_hash: str
    count: int = 0


@dataclass
class BagContents:
    """What a bag holds: channels, schemas, chunk indexes and statistics (from a writer or a scan)."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    chunk_indexes: list[ChunkIndex] = field(default_factory=list)
    metadata_indexes: list[MetadataIndex] = field(default_factory=list)
    counts: dict[int, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None

    def note_message(self, channel_id: int, log_time: int) -> None:
        self.counts[channel_id] = self.counts.get(channel_id, 0) + 1
        self.start_ns = log_time if self.start_ns is None else min(self.start_ns, log_time)
        self.end_ns = log_time if self.end_ns is None else max(self.end_ns, log_time)

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())


def qos_yaml(profiles: list[dict[str, Any]]) -> str:
    """The offered QoS profiles as the YAML string of rosbag2's channel metadata."""
    return yaml.safe_dump(profiles, default_flow_style=False, sort_keys=False).strip() if profiles else ''


def summary_bytes(contents: BagContents, offset: int) -> bytes:
    """Data end, summary section, summary offsets, footer and end magic, to be written at `offset`."""
    data_end = record_bytes(DataEnd(data_section_crc=0))
    summary_start = offset + len(data_end)
    builder = RecordBuilder()
    offsets = []

    def group(opcode: int, records: list[Any]) -> None:
        start = builder.count
        for record in records:
            record.write(builder)
        offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                     group_length=builder.count - start))

    group(Opcode.SCHEMA, list(contents.schemas.values()))
    group(Opcode.CHANNEL, list(contents.channels.values()))
    group(Opcode.STATISTICS, [Statistics(
        attachment_count=0, channel_count=len(contents.channels),
        channel_message_counts={cid: contents.counts.get(cid, 0) for cid in contents.channels},
        chunk_count=len(contents.chunk_indexes), message_count=contents.message_count,
        message_end_time=contents.end_ns or 0, message_start_time=contents.start_ns or 0,
        metadata_count=len(contents.metadata_indexes), schema_count=len(contents.schemas))])
    group(Opcode.CHUNK_INDEX, contents.chunk_indexes)
    group(Opcode.METADATA_INDEX, contents.metadata_indexes)
    summary_offset_start = summary_start + builder.count
    for offset in offsets:
        offset.write(builder)
    summary = builder.end()
    crc = zlib.crc32(summary)
    crc = zlib.crc32(struct.pack('<BQQQ', Opcode.FOOTER, 20, summary_start, summary_offset_start), crc)
    footer = record_bytes(Footer(summary_start=summary_start, summary_offset_start=summary_offset_start,
                                 summary_crc=crc))
    return data_end + summary + footer + MAGIC


def bag_file_name(bag_dir: Path) -> str:
    """The MCAP file of a bag folder, named as rosbag2 names it."""
    return f'{bag_dir.name}_0.mcap'


def metadata_document(bag_dir: Path, channels: list[BagChannel], start_ns: int | None, end_ns: int | None,
                      custom_data: dict[str, str] | None = None) -> dict[str, Any]:
    """The content of a bag folder's metadata.yaml (rosbag2 Jazzy, version 9)."""
    total = sum(c.count for c in channels)
    start = int(start_ns or 0)
    duration = max(0, int(end_ns or 0) - start) + (1 if total else 0)
    name = bag_file_name(bag_dir)
    return {'rosbag2_bagfile_information': {
        'version': METADATA_VERSION,
        'storage_identifier': 'mcap',
        'duration': {'nanoseconds': duration},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': total,
        'topics_with_message_count': [
            {'topic_metadata': {'name': c.topic, 'type': c.msgtype, 'serialization_format': 'cdr',
                                # version 9 writes the QoS list itself (the channel keeps the string)
                                'offered_qos_profiles': c.offered_qos,
                                'type_description_hash': c.type_hash},
             'message_count': c.count}
            for c in channels],
        'compression_format': '',
        'compression_mode': '',
        'relative_file_paths': [name],
        'files': [{'path': name, 'starting_time': {'nanoseconds_since_epoch': start},
                   'duration': {'nanoseconds': duration}, 'message_count': total}],
        'custom_data': custom_data or {},
        'ros_distro': ROS_DISTRO,
    }}


def write_metadata(bag_dir: Path, document: dict[str, Any]) -> None:
    """Write metadata.yaml atomically (a temporary file, then rename): a complete file or the old one."""
    path = bag_dir / 'metadata.yaml'
    tmp = bag_dir / '.metadata.yaml.tmp'
    with open(tmp, 'w') as handle:
        yaml.safe_dump(document, handle, default_flow_style=False, sort_keys=False)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def channel_from_record(channel: Channel, schema: Schema | None, count: int = 0) -> BagChannel:
    """A BagChannel from an MCAP channel record of a rosbag2 bag (QoS and hash from its metadata)."""
    qos_text = channel.metadata.get('offered_qos_profiles', '')
    try:
        qos = yaml.safe_load(qos_text) if qos_text else []
    except yaml.YAMLError:
        qos = []
    return BagChannel(channel.id, channel.topic, schema.name if schema else '', channel.schema_id,
                      qos if isinstance(qos, list) else [], channel.metadata.get('topic_type_hash', ''), count)


class BagWriter:
    """Writes one bag folder: ``<dir>/<dir name>_0.mcap`` and ``metadata.yaml`` (see the module docstring).

    Raises OSError from the file system (a full disk included) on any call that writes; the
    caller may still ``close`` what was written before.
    """

    def __init__(self, bag_dir: Path, chunk_age_s: float = CHUNK_AGE_S, chunk_bytes: int = CHUNK_BYTES) -> None:
        self.dir = Path(bag_dir)
        self.dir.mkdir(parents=True, exist_ok=False)
        self.path = self.dir / bag_file_name(self.dir)
        self._stream = open(self.path, 'wb', buffering=0)
        self._chunk_age_s = chunk_age_s
        self._chunk_bytes = chunk_bytes
        self.contents = BagContents()
        self.channels: dict[int, BagChannel] = {}
        self._schema_ids: dict[str, int] = {}
        self._chunk = bytearray()
        self._chunk_index: dict[int, list[tuple[int, int]]] = {}
        self._chunk_start_ns = 0
        self._chunk_end_ns = 0
        self._chunk_opened = 0.0
        self._offset = 0
        self.closed = False
        self._write(MAGIC + record_bytes(Header(profile=PROFILE, library=LIBRARY)))
        write_metadata(self.dir, metadata_document(self.dir, [], None, None, {'ffr_state': 'recording'}))

    def _write(self, data: bytes) -> None:
        """Write all of `data` or nothing: a write cut by an error (a full disk) is taken back, so
        the file ends after the last complete record and can still be closed there."""
        start = self._offset
        view = memoryview(data)
        try:
            while view:
                written = self._stream.write(view)
                view = view[written:]
        except OSError:
            self._stream.truncate(start)
            self._stream.seek(start)
            raise
        self._offset = start + len(data)

    def add_channel(self, topic: str, msgtype: str, msgdef: str, offered_qos: list[dict[str, Any]],
                    type_hash: str) -> int:
        """Add a topic (its schema once per type); return its channel id. Written to the file at once."""
        records = b''
        schema_id = self._schema_ids.get(msgtype)
        if schema_id is None:
            schema_id = len(self._schema_ids) + 1
            schema = Schema(id=schema_id, name=msgtype, encoding='ros2msg', data=msgdef.encode())
            self._schema_ids[msgtype] = schema_id
            self.contents.schemas[schema_id] = schema
            records += record_bytes(schema)
        channel_id = len(self.channels) + 1
        channel = Channel(id=channel_id, topic=topic, message_encoding='cdr', schema_id=schema_id,
                          metadata={'offered_qos_profiles': qos_yaml(offered_qos), 'topic_type_hash': type_hash})
        self.contents.channels[channel_id] = channel
        self.contents.counts[channel_id] = 0
        self.channels[channel_id] = BagChannel(channel_id, topic, msgtype, schema_id, offered_qos, type_hash)
        self._write(records + record_bytes(channel))
        return channel_id

    def write(self, channel_id: int, timestamp_ns: int, data: bytes, sequence: int = 0) -> None:
        """Append one message's bytes at `timestamp_ns` (log and publish time) to the open chunk."""
        # Called for every message the recorder takes (about ten per control tick), on the cores
        # the loop runs on: plain comparisons and local names instead of min/max and helper calls.
        chunk = self._chunk
        if not chunk:
            self._chunk_opened = time.monotonic()
            self._chunk_start_ns = self._chunk_end_ns = timestamp_ns
        elif timestamp_ns < self._chunk_start_ns:
            self._chunk_start_ns = timestamp_ns
        elif timestamp_ns > self._chunk_end_ns:
            self._chunk_end_ns = timestamp_ns
        entries = self._chunk_index.get(channel_id)
        if entries is None:
            entries = self._chunk_index[channel_id] = []
        entries.append((timestamp_ns, len(chunk)))
        chunk += _MESSAGE_HEAD.pack(Opcode.MESSAGE, _MESSAGE_FIELDS_BYTES + len(data), channel_id,
                                    sequence & 0xFFFFFFFF, timestamp_ns, timestamp_ns)
        chunk += data
        contents = self.contents
        counts = contents.counts
        counts[channel_id] = counts.get(channel_id, 0) + 1  # as BagContents.note_message
        if contents.start_ns is None:
            contents.start_ns = contents.end_ns = timestamp_ns
        elif timestamp_ns < contents.start_ns:
            contents.start_ns = timestamp_ns
        elif timestamp_ns > contents.end_ns:
            contents.end_ns = timestamp_ns
        self.channels[channel_id].count += 1
        if len(chunk) >= self._chunk_bytes:
            self.flush()

    def tick(self) -> None:
        """Close the open chunk if its first message is ``chunk_age_s`` old (call this often)."""
        if self._chunk and time.monotonic() - self._chunk_opened >= self._chunk_age_s:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk: write it and its message indexes to the file."""
        if not self._chunk:
            return
        records = bytes(self._chunk)
        chunk = chunk_record(records, self._chunk_start_ns, self._chunk_end_ns)
        chunk_start = self._offset
        indexes = b''
        offsets = {}
        for channel_id, entries in self._chunk_index.items():
            offsets[channel_id] = chunk_start + len(chunk) + len(indexes)
            indexes += record_bytes(MessageIndex(channel_id=channel_id, records=entries))
        # one write: a kill cuts at most this chunk, which recovery then drops whole
        self._write(chunk + indexes)
        self.contents.chunk_indexes.append(ChunkIndex(
            message_start_time=self._chunk_start_ns, message_end_time=self._chunk_end_ns,
            chunk_start_offset=chunk_start, chunk_length=len(chunk), message_index_offsets=offsets,
            message_index_length=len(indexes), compression='', compressed_size=len(records),
            uncompressed_size=len(records)))
        self._chunk = bytearray()
        self._chunk_index = {}

    def close(self, custom_data: dict[str, str] | None = None) -> None:
        """Close the last chunk, write the summary and metadata.yaml; safe to call twice."""
        if self.closed:
            return
        self.closed = True
        try:
            self.flush()
            metadata = metadata_document(self.dir, list(self.channels.values()), self.contents.start_ns,
                                         self.contents.end_ns, custom_data)
            text = yaml.safe_dump(metadata['rosbag2_bagfile_information'], default_flow_style=False, sort_keys=False)
            meta_record = record_bytes(Metadata(name='rosbag2', metadata={'serialized_metadata': text}))
            self.contents.metadata_indexes.append(MetadataIndex(offset=self._offset, length=len(meta_record),
                                                                name='rosbag2'))
            self._write(meta_record)
            self._write(summary_bytes(self.contents, self._offset))
            os.fsync(self._stream.fileno())
        finally:
            self._stream.close()
        write_metadata(self.dir, metadata)
