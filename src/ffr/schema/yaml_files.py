"""Read a scenario or model YAML file the way ROS 2 reads a parameter file, and strictly.

PyYAML follows YAML 1.1, which disagrees with ROS 2's parameter parser (``rcl_yaml_param_parser``,
libyaml plus ``strtoll``/``strtod``) on plain scalars: PyYAML reads ``1e-3`` as a string and
``yes``/``on`` as booleans, ROS reads ``1e-3`` as a double. Our files are ROS parameter files,
so the batch runner must see the numbers the nodes see. This loader types plain (unquoted)
scalars as ROS does:

* ``true``/``True``/``TRUE``, ``false``/``False``/``FALSE``: booleans; ``yes``/``no``/``on``/
  ``off`` stay strings (a boolean key then refuses them: write ``true`` or ``false``);
* a decimal or hexadecimal integer: int;
* anything ``strtod`` reads whole (``1e-3``, ``2.0e11``, ``.5``, ``5.``) and ``.inf``/``.nan``: float;
* ``null``, ``~`` or nothing: None;
* everything else, and anything quoted: a string.

It also refuses what PyYAML lets through silently: a key given twice in one mapping (PyYAML
keeps the last), a file that is not UTF-8 text (binary files, other encodings), and, like ROS,
a list that mixes integers and decimals (``[0, 0, 3.5]``: ROS's parser stops on it).
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from ffr.errors import InputError

_INT = re.compile(r"^[-+]?(0|[1-9][0-9]*|0[xX][0-9a-fA-F]+)$")
_FLOAT = re.compile(
    r"^[-+]?(([0-9]+\.[0-9]*|\.[0-9]+|[0-9]+)([eE][-+]?[0-9]+)?|\.(inf|Inf|INF)|inf(inity)?|INF(INITY)?|Inf(inity)?)$"
    r"|^(\.(nan|NaN|NAN)|nan|NaN|NAN)$")
_BOOL = {"true": True, "True": True, "TRUE": True, "false": False, "False": False, "FALSE": False}
_NULL = {"", "~", "null", "Null", "NULL"}
#: the largest file read: scenario and model files are a few kB; a larger one is a wrong file
MAX_FILE_BYTES = 4 * 1024 * 1024


class _RosLikeLoader(yaml.SafeLoader):
    """SafeLoader whose plain scalars are typed as ROS 2's parameter parser types them."""


# Drop every implicit resolver of YAML 1.1 and type plain scalars in construct_scalar instead.
_RosLikeLoader.yaml_implicit_resolvers = {}


def _plain_scalar(loader: _RosLikeLoader, node: yaml.ScalarNode) -> Any:
    text = loader.construct_scalar(node)
    if node.style:  # quoted or block scalar: always a string
        return text
    if text in _NULL:
        return None
    if text in _BOOL:
        return _BOOL[text]
    if _INT.match(text):
        return int(text, 0)
    if _FLOAT.match(text):
        lowered = text.lower().lstrip("+-")
        sign = -1.0 if text.startswith("-") else 1.0
        if lowered in (".inf", "inf", "infinity"):
            return sign * float("inf")
        if lowered in (".nan", "nan"):
            return float("nan")
        return float(text)
    return text


def _mapping(loader: _RosLikeLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    loader.flatten_mapping(node)
    out: dict = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in out:
            raise yaml.constructor.ConstructorError(
                "while reading a mapping", node.start_mark,
                f"found the key {key!r} twice (YAML keeps only the last one; give each key once)",
                key_node.start_mark)
        out[key] = loader.construct_object(value_node, deep=True)
    return out


def _sequence(loader: _RosLikeLoader, node: yaml.SequenceNode, deep: bool = False) -> list:
    items = [loader.construct_object(child, deep=True) for child in node.value]
    numeric = [type(v) for v in items if isinstance(v, (int, float)) and not isinstance(v, bool)]
    if int in numeric and float in numeric:
        raise yaml.constructor.ConstructorError(
            "while reading a list", node.start_mark,
            f"the list {items!r} mixes integers and decimals, which ROS 2's parameter parser refuses; "
            "write every element as a decimal (0.0, not 0)", node.start_mark)
    return items


_RosLikeLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SCALAR_TAG, _plain_scalar)
_RosLikeLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _mapping)
_RosLikeLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _sequence)


def parse_yaml_text(text: str, source: str = "<text>", error: type[InputError] = InputError) -> Any:
    """The content of YAML `text`, typed as ROS types parameter files.

    Raises:
        error: the text is not valid YAML, or it repeats a key, or it mixes integer and decimal
            list elements; the message names `source`, the line and the column.
    """
    try:
        return yaml.load(text, Loader=_RosLikeLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise error(f"{source} is not valid YAML: {' '.join(str(exc).split())}") from None


def read_text_file(path: str | Path, error: type[InputError] = InputError, what: str = "file") -> str:
    """The text of `path`, which must be UTF-8 text (not binary, not another encoding).

    Raises:
        error: the file cannot be read, is larger than ``MAX_FILE_BYTES``, holds a NUL byte
            (binary), or is not UTF-8; the message names the file and the byte offset.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise error(f"{what} {str(path)!r} is {size} bytes; allowed: a YAML text file of at most "
                        f"{MAX_FILE_BYTES} bytes (is this the right file?)")
        data = path.read_bytes()
    except OSError as exc:
        raise error(f"{what} {str(path)!r} cannot be read: {exc.strerror}") from None
    nul = data.find(b"\x00")
    if nul >= 0:
        raise error(f"{what} {str(path)!r} is a binary file (a NUL byte at offset {nul}); allowed: a YAML text file")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{what} {str(path)!r} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
                    "allowed: a YAML text file in UTF-8") from None


def load_yaml_file(path: str | Path, error: type[InputError] = InputError, what: str = "file") -> Any:
    """The content of the YAML file `path`, read with ``read_text_file`` and ``parse_yaml_text``."""
    return parse_yaml_text(read_text_file(path, error, what), f"{what} {str(path)!r}", error)
