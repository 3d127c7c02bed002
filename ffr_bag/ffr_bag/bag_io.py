"""Type store with the bench's interface types, and reading rosbag2 bags back as messages."""
from __future__ import annotations

import os
import sys
from collections import Counter
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.base import Nodetype

if TYPE_CHECKING:
    from collections.abc import Iterable, Iterator

    from rosbags.interfaces import Connection
    from rosbags.typesys.store import Typestore


# Space held back in the bag folder (a file given back when the disk fills) so that the bag can
# still be closed and the run's own outputs written when they share its disk: closing writes the
# open chunk (at most 1 MB; 0.25 s of a fast lock-step run is a few hundred kB), the chunk indexes,
# metadata.yaml and a summary of about 20 kB of schemas plus 300 bytes per chunk; the plant's
# report, summary.json and the time series then need the rest. 0.5 MB was too little: the close
# took it all and a run with its output folder on the full disk lost its summary.json.
RESERVE_BYTES = 2 * 1024 * 1024


class MessageTypeError(LookupError):
    """A message type is neither in the Jazzy type store nor in any installed interface package."""


class BagReadError(RuntimeError):
    """A bag cannot be opened or holds a topic that was asked for but is not there."""


def interface_share_dirs() -> list[Path]:
    """Return the `share/` folders searched for `.msg` files, in search order.

    The prefixes of `AMENT_PREFIX_PATH` come first (a sourced Jazzy workspace), then the
    running Python's prefix, where the PyPI ROS wheels and the venv-installed `ffr_msgs` live
    (the venv sets no `AMENT_PREFIX_PATH`).
    """
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    dirs: list[Path] = []
    for prefix in prefixes:
        share = Path(prefix) / 'share'
        if share not in dirs:
            dirs.append(share)
    return dirs


def find_msg_file(msgtype: str) -> Path:
    """Return the `.msg` file that defines `msgtype` ("pkg/msg/Name").

    Raises:
        MessageTypeError: `msgtype` is not of the form pkg/msg/Name or no share folder has it.
    """
    parts = msgtype.split('/')
    if len(parts) != 3 or parts[1] != 'msg' or not parts[0] or not parts[2]:
        raise MessageTypeError(
            f'message type {msgtype!r} is not of the form "<package>/msg/<Name>"')
    package, _, name = parts
    searched = interface_share_dirs()
    for share in searched:
        candidate = share / package / 'msg' / f'{name}.msg'
        if candidate.is_file():
            return candidate
    raise MessageTypeError(
        f'message type {msgtype!r}: no {package}/msg/{name}.msg under '
        f'{", ".join(str(s) for s in searched)}; build and install its interface package')


def _referenced_types(fields: list[tuple[str, Any]]) -> list[str]:
    """Return the complex (non-base) type names that a field list refers to."""
    names = []
    for _, (nodetype, detail) in fields:
        if nodetype == Nodetype.NAME:
            names.append(detail)
        elif nodetype in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            (inner_type, inner_detail), _ = detail
            if inner_type == Nodetype.NAME:
                names.append(inner_detail)
    return names


def ensure_msgtype(typestore: Typestore, msgtype: str) -> None:
    """Register `msgtype` and every type it refers to from their `.msg` files, where missing.

    Types parsed from the `.msg` text get the same RIHS01 type hash as the middleware computes
    for them, so a bag records the hash a Jazzy `ros2 bag` expects.

    Raises:
        MessageTypeError: a needed type has no `.msg` file in any share folder.
    """
    pending = [msgtype]
    while pending:
        name = pending.pop()
        if name in typestore.fielddefs:
            continue
        definitions = get_types_from_msg(find_msg_file(name).read_text(), name)
        missing = [
            ref for defined in definitions.values() for ref in _referenced_types(defined[1])
            if ref not in typestore.fielddefs and ref not in definitions
        ]
        if missing:
            pending.append(name)
            pending.extend(missing)
            continue
        typestore.register(definitions)


def bench_typestore(msgtypes: Iterable[str] = ()) -> Typestore:
    """Return a ROS 2 Jazzy type store that also knows `msgtypes` (e.g. the ffr_msgs types)."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    for msgtype in msgtypes:
        ensure_msgtype(typestore, msgtype)
    return typestore


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: where it was, when, and its bytes and decoded value."""

    topic: str
    msgtype: str
    timestamp_ns: int
    raw: bytes
    message: Any


class BagReader:
    """Iterates over the messages of one open bag; made by `open_bag_reader`."""

    def __init__(self, reader: AnyReader) -> None:
        self._reader = reader

    @property
    def topics(self) -> dict[str, str]:
        """Topic name -> message type of every topic in the bag."""
        return {c.topic: c.msgtype for c in self._reader.connections}

    @property
    def message_counts(self) -> dict[str, int]:
        """Topic name -> number of messages recorded on it (from the bag's own index)."""
        counts: Counter[str] = Counter()
        for connection in self._reader.connections:
            counts[connection.topic] += connection.msgcount
        return dict(counts)

    def _connections(self, topics: Iterable[str] | None) -> list[Connection]:
        if topics is None:
            return list(self._reader.connections)
        wanted = set(topics)
        unknown = wanted - set(self.topics)
        if unknown:
            raise BagReadError(
                f'topics {sorted(unknown)} are not in the bag; it has {sorted(self.topics)}')
        return [c for c in self._reader.connections if c.topic in wanted]

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
        """Yield the messages of `topics` (all topics when None) in timestamp order, decoded."""
        for connection, timestamp, raw in self._reader.messages(
                connections=self._connections(topics)):
            yield BagMessage(
                topic=connection.topic,
                msgtype=connection.msgtype,
                timestamp_ns=timestamp,
                raw=bytes(raw),
                message=self._reader.deserialize(raw, connection.msgtype),
            )


@contextmanager
def open_bag_reader(path: str | Path) -> Iterator[BagReader]:
    """Open a rosbag2 bag (MCAP or sqlite3) for reading; the types come from the bag itself.

    Raises:
        BagReadError: `path` is not a bag folder.
    """
    path = Path(path)
    if not (path / 'metadata.yaml').is_file():
        raise BagReadError(f'bag path {str(path)!r} has no metadata.yaml; is it a rosbag2 folder?')
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        yield BagReader(reader)


def read_messages(path: str | Path, topics: Iterable[str] | None = None) -> list[BagMessage]:
    """Return all messages of `topics` (all when None) of the bag at `path`, decoded."""
    with open_bag_reader(path) as reader:
        return list(reader.messages(topics))


def messages_by_key(bag: Path, wanted: dict[str, str]) -> dict[str, list[Any]]:
    """Read the messages of `wanted` (key -> topic) from `bag`: key -> its topic's messages in bag
    order; a topic the bag lacks gives an empty list."""
    got: dict[str, list[Any]] = {key: [] for key in wanted}
    with open_bag_reader(bag) as reader:
        present = {key: topic for key, topic in wanted.items() if topic in reader.topics}
        names = {topic: key for key, topic in present.items()}
        for message in reader.messages(list(present.values())):
            got[names[message.topic]].append(message.message)
    return got
