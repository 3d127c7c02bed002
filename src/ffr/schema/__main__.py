"""Command line of the schema, for the docs and the shell scripts.

``python -m ffr.schema markdown`` prints the key reference (docs/parameters.md).
``python -m ffr.schema check-value SECTION.KEY VALUE`` checks one value as a scenario file's
``SECTION.KEY`` (the run scripts check their arguments with it): it prints the value as read and
exits 0, or prints the error and exits 2. VALUE is read as a YAML scalar, as in a file.
"""
from __future__ import annotations

import sys

from ffr.errors import InputError


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if args[:1] == ["markdown"] and len(args) == 1:
        from ffr.schema.reference import markdown
        sys.stdout.write(markdown())
        return 0
    if args[:1] == ["check-value"] and len(args) == 3:
        from ffr.schema.scenario import key
        from ffr.schema.yaml_files import parse_yaml_text
        try:
            spec = key(args[1])
        except KeyError as exc:
            print(f"ffr.schema: {exc.args[0]}", file=sys.stderr)
            return 2
        try:
            value = spec.check(parse_yaml_text(args[2], args[1]), args[1])
        except InputError as exc:
            print(exc, file=sys.stderr)
            return 2
        print(value)
        return 0
    print("usage: python -m ffr.schema markdown | check-value SECTION.KEY VALUE", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
