"""Finish a rosbag2 MCAP bag whose writer was killed: keep every complete chunk, add the summary.

``recover_bag(BAG)`` scans the MCAP file's top-level records (header, schemas, channels, chunks
and their message indexes, metadata), cuts the file after the last complete chunk (a chunk cut
by the kill is dropped whole: the writer closes chunks every ``mcap_bag.CHUNK_AGE_S``), writes the
message indexes that chunk still lacked, then the data end, summary and footer, and rewrites
``metadata.yaml`` from what the file holds. It works in place, so it needs no room for a copy
(a bag on a full disk is recovered too). A bag that is already finished is left as it is, apart
from a ``metadata.yaml`` that disagrees with it, which is rewritten.
"""
from __future__ import annotations

import io
import os
import struct
from dataclasses import dataclass
from pathlib import Path

import yaml
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, ChunkIndex, MessageIndex, Metadata, MetadataIndex, Schema

from ffr.bagfile.mcap_bag import (MAGIC, BagContents, channel_from_record, metadata_document, record_bytes,
                                  summary_bytes, write_metadata)
from ffr.errors import InputError

_RECORD_HEAD = struct.Struct('<BQ')
_CHUNK_FIELDS = struct.Struct('<QQQI')
_MESSAGE_FIELDS = struct.Struct('<HIQQ')


#: The file in which the recorder keeps space in reserve for closing a bag on a full disk.
RESERVE_FILE = '.ffr_reserve'


class BagRecoveryError(InputError):
    """A path is not a rosbag2 MCAP bag this module can read; the message says why."""


@dataclass
class RecoveryReport:
    """What ``recover_bag`` found and did."""

    bag: Path
    was_finished: bool
    messages: int
    counts: dict[str, int]
    dropped_bytes: int

    def describe(self) -> str:
        state = 'was finished already' if self.was_finished else \
            f'recovered ({self.dropped_bytes} bytes of an unfinished chunk dropped)'
        per_topic = ', '.join(f'{topic} {count}' for topic, count in sorted(self.counts.items()))
        return f'{self.bag}: {state}; {self.messages} messages: {per_topic}'


def bag_mcap_file(bag: Path) -> Path:
    """The one MCAP file of a bag folder (or `bag` itself when it is an .mcap file)."""
    bag = Path(bag)
    if bag.is_file():
        if bag.suffix != '.mcap':
            raise BagRecoveryError(f'bag = {str(bag)!r} is not allowed; allowed: a bag folder or an .mcap file')
        return bag
    if not bag.is_dir():
        raise BagRecoveryError(f'bag = {str(bag)!r} does not exist')
    files = sorted(bag.glob('*.mcap'))
    if len(files) != 1:
        raise BagRecoveryError(f'bag folder {str(bag)!r} holds {len(files)} .mcap files; allowed: exactly one')
    return files[0]


def is_finished(path: Path) -> bool:
    """True when the MCAP file ends with a footer and the closing magic."""
    size = path.stat().st_size
    if size < 8 + 9 + 20 + 8:
        return False
    with open(path, 'rb') as handle:
        handle.seek(size - 37)
        tail = handle.read(37)
    return tail[-8:] == MAGIC and tail[0] == Opcode.FOOTER


def _message_indexes(records: bytes) -> dict[int, list[tuple[int, int]]]:
    """Channel id -> (log time, offset in the chunk) of every message record in a chunk's records."""
    indexes: dict[int, list[tuple[int, int]]] = {}
    pos = 0
    while pos + 9 <= len(records):
        opcode, length = _RECORD_HEAD.unpack_from(records, pos)
        if opcode == Opcode.MESSAGE:
            channel_id, _, log_time, _ = _MESSAGE_FIELDS.unpack_from(records, pos + 9)
            indexes.setdefault(channel_id, []).append((log_time, pos))
        pos += 9 + length
    return indexes


def scan(path: Path) -> tuple[BagContents, int, dict[int, list[tuple[int, int]]] | None]:
    """Read the top-level records of an MCAP file up to where it is cut or its data ends.

    Returns what the complete records hold, the offset where the data section may be cut, and
    the message indexes the last chunk still lacks (None when it has all it needs).
    """
    contents = BagContents()
    size = path.stat().st_size
    with open(path, 'rb') as handle:
        if handle.read(8) != MAGIC:
            raise BagRecoveryError(f'{str(path)!r} is not an MCAP file (no MCAP magic at its start)')
        pos = 8
        cut = 8
        pending: dict[int, list[tuple[int, int]]] | None = None
        pending_chunk: ChunkIndex | None = None
        seen_indexes: set[int] = set()
        while pos + 9 <= size:
            handle.seek(pos)
            opcode, length = _RECORD_HEAD.unpack(handle.read(9))
            end = pos + 9 + length
            if end > size or opcode in (Opcode.DATA_END, Opcode.FOOTER):
                break
            body = handle.read(length)
            if opcode != Opcode.MESSAGE_INDEX and pending_chunk is not None:
                pending, pending_chunk, seen_indexes = None, None, set()
            if opcode == Opcode.SCHEMA:
                schema = Schema.read(ReadDataStream(io.BytesIO(body)))
                contents.schemas[schema.id] = schema
            elif opcode == Opcode.CHANNEL:
                channel = Channel.read(ReadDataStream(io.BytesIO(body)))
                contents.channels[channel.id] = channel
                contents.counts.setdefault(channel.id, 0)
            elif opcode == Opcode.METADATA:
                metadata = Metadata.read(ReadDataStream(io.BytesIO(body)))
                contents.metadata_indexes.append(MetadataIndex(offset=pos, length=9 + length, name=metadata.name))
            elif opcode == Opcode.CHUNK:
                start_ns, end_ns, uncompressed_size, _ = _CHUNK_FIELDS.unpack_from(body, 0)
                (compression_length,) = struct.unpack_from('<I', body, _CHUNK_FIELDS.size)
                compression = body[_CHUNK_FIELDS.size + 4:_CHUNK_FIELDS.size + 4 + compression_length].decode()
                if compression:
                    raise BagRecoveryError(f'{str(path)!r}: chunk at byte {pos} is {compression}-compressed; '
                                           'allowed: uncompressed chunks (as the bench recorder writes them)')
                records = body[_CHUNK_FIELDS.size + 4 + compression_length + 8:]
                indexes = _message_indexes(records)
                for channel_id, entries in indexes.items():
                    for log_time, _ in entries:
                        contents.note_message(channel_id, log_time)
                pending_chunk = ChunkIndex(
                    message_start_time=start_ns, message_end_time=end_ns, chunk_start_offset=pos,
                    chunk_length=9 + length, message_index_offsets={}, message_index_length=0,
                    compression='', compressed_size=len(records), uncompressed_size=uncompressed_size)
                contents.chunk_indexes.append(pending_chunk)
                pending, seen_indexes = indexes, set()
            elif opcode == Opcode.MESSAGE_INDEX and pending_chunk is not None:
                index = MessageIndex.read(ReadDataStream(io.BytesIO(body)))
                pending_chunk.message_index_offsets[index.channel_id] = pos
                pending_chunk.message_index_length = end - (pending_chunk.chunk_start_offset
                                                            + pending_chunk.chunk_length)
                seen_indexes.add(index.channel_id)
            pos = end
            cut = end
    missing = None
    if pending is not None:
        missing = {cid: entries for cid, entries in pending.items() if cid not in seen_indexes} or None
    return contents, cut, missing


def _metadata_from(bag_dir: Path, contents: BagContents, custom: dict[str, str]) -> dict:
    channels = [channel_from_record(channel, contents.schemas.get(channel.schema_id), contents.counts.get(cid, 0))
                for cid, channel in sorted(contents.channels.items())]
    return metadata_document(bag_dir, channels, contents.start_ns, contents.end_ns, custom)


def recover_bag(bag: Path) -> RecoveryReport:
    """Finish the bag at `bag` in place (see the module docstring) and return what it holds.

    Raises:
        BagRecoveryError: `bag` is no bag folder with one MCAP file, or not an MCAP file.
    """
    path = bag_mcap_file(Path(bag))
    bag_dir = path.parent
    # the space a recorder keeps in reserve (ffr_bag.recorder) is free space for the summary
    (bag_dir / RESERVE_FILE).unlink(missing_ok=True)
    finished = is_finished(path)
    contents, cut, missing = scan(path)
    size = path.stat().st_size
    counts = {channel.topic: contents.counts.get(cid, 0) for cid, channel in contents.channels.items()}
    if finished:
        document = _metadata_from(bag_dir, contents, {})
        meta = bag_dir / 'metadata.yaml'
        current = yaml.safe_load(meta.read_text()) if meta.is_file() else None
        listed = {t['topic_metadata']['name']: t['message_count'] for t in
                  ((current or {}).get('rosbag2_bagfile_information') or {}).get('topics_with_message_count', [])}
        if listed != counts:
            write_metadata(bag_dir, document)
        return RecoveryReport(bag_dir, True, contents.message_count, counts, 0)
    tail = b''
    if missing:
        chunk = contents.chunk_indexes[-1]
        for channel_id, entries in sorted(missing.items()):
            chunk.message_index_offsets[channel_id] = cut + len(tail)
            tail += record_bytes(MessageIndex(channel_id=channel_id, records=entries))
        chunk.message_index_length = cut + len(tail) - (chunk.chunk_start_offset + chunk.chunk_length)
    # the metadata record rosbag2 writes at close, then the summary the writer never wrote
    document = _metadata_from(bag_dir, contents, {'ffr_recovered': 'true'})
    text = yaml.safe_dump(document['rosbag2_bagfile_information'], default_flow_style=False, sort_keys=False)
    meta_record = record_bytes(Metadata(name='rosbag2', metadata={'serialized_metadata': text}))
    contents.metadata_indexes.append(MetadataIndex(offset=cut + len(tail), length=len(meta_record), name='rosbag2'))
    tail += meta_record
    with open(path, 'r+b') as handle:
        handle.truncate(cut)
        handle.seek(cut)
        handle.write(tail + summary_bytes(contents, cut + len(tail)))
        handle.flush()
        os.fsync(handle.fileno())
    write_metadata(bag_dir, document)
    return RecoveryReport(bag_dir, False, contents.message_count, counts, size - cut)


def main(argv: list[str] | None = None) -> int:
    """``python -m ffr.bagfile.recovery [--check] BAG``: recover BAG, or with --check exit 0 when
    its MCAP file is finished and 1 when it is not (what run_scenario.sh asks)."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(prog='python -m ffr.bagfile.recovery')
    parser.add_argument('--check', action='store_true', help='only tell whether the bag is finished')
    parser.add_argument('bag', type=Path)
    args = parser.parse_args(argv)
    try:
        path = bag_mcap_file(args.bag)
        if args.check:
            return 0 if is_finished(path) else 1
        print(recover_bag(args.bag).describe())
    except (BagRecoveryError, OSError) as error:
        print(f'bag recovery: {error}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
