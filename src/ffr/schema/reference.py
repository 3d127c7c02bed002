"""The key reference of ``docs/parameters.md``, generated from the schema tables.

``python -m ffr.schema markdown > docs/parameters.md`` writes it; a test fails when the file in
the repository differs from what the schema generates now.
"""
from __future__ import annotations

from ffr.schema import model, scenario
from ffr.schema.keys import Key, Section

HEADER = """# Parameter and model-file keys

Generated from `src/ffr/schema/` by `make docs` (`python -m ffr.schema markdown`); do not edit by
hand: CI fails when this file and the schema differ. Every reader uses these rules: `ffr-sim`,
the batch runner, the campaign, the three ROS nodes (their parameter descriptors are built from
the same tables) and the run scripts.

How values are read (as ROS 2's parameter parser reads them): `1e-3` and `2.0e11` are numbers;
`3` is an integer and a number; `true`/`false` are booleans (`yes`, `on` are not); anything
quoted is a string; a list may not mix integers and decimals (`[0.0, 0.0, 3.5]`, not
`[0, 0, 3.5]`); a key given twice, a binary or non-UTF-8 file is refused. An integer key refuses
`3.9` and `3.0`. A refused value gives `<where> = <value> is not allowed; allowed: <what>`.
"""


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _default(key: Key) -> str:
    if key.default_note:
        return _cell(key.default_note)
    if key.required:
        return "required"
    if key.default is None:
        return ""
    if key.default == "":
        return '`""`'
    value = key.default
    if isinstance(value, bool):
        value = "true" if value else "false"
    return f"`{value}`"


def section_table(section: Section, node_only: bool | None = None) -> str:
    """A markdown table of `section`'s keys (``node_only``: None all, True/False those only)."""
    rows = ["| key | type | unit | allowed | default | what it is |", "| --- | --- | --- | --- | --- | --- |"]
    for key in section.keys:
        if node_only is not None and key.node_only != node_only:
            continue
        what = key.description + (f" ({key.why})" if key.why else "")
        rows.append(f"| `{key.name}` | {key.kind} | {_cell(key.unit)} | {_cell(key.allowed())} | "
                    f"{_default(key)} | {_cell(what)} |")
    return "\n".join(rows)


def markdown() -> str:
    """The whole reference page."""
    parts = [HEADER, "## Scenario parameter files\n",
             "One ROS 2 parameter file per scenario, `<node>: {ros__parameters: {...}}` for the three "
             "nodes. Any key ending in `_topic` renames one of that node's topics (a ROS topic name).\n"]
    for section in scenario.SECTIONS.values():
        parts.append(f"### `{section.name}`: {section.description}\n")
        parts.append(section_table(section, node_only=False) + "\n")
        if any(k.node_only for k in section.keys):
            parts.append(f"Set by the run scripts on the `{section.name}` command line, not in a scenario file:\n")
            parts.append(section_table(section, node_only=True) + "\n")
    parts.append("## Model files\n")
    parts.append("The format is explained with examples in `params/models/README.md`; these are the keys of "
                 "each mapping.\n")
    for section in model.SECTIONS:
        parts.append(f"### `{section.name}`: {section.description}\n")
        parts.append(section_table(section) + "\n")
    return "\n".join(parts)
