#!/usr/bin/env python3
"""Checks a generated `aviary_msgs.py` against the generated JSON schemas.

Usage: check_python_msgs.py MODULE JSON

MODULE is the generated module file (`aviary interfaces --python`) or the directory
holding `aviary_msgs.py`; JSON is the output of `aviary interfaces --json`. For every
message of the JSON it asserts that the module has a ctypes class with the same
`ctypes.sizeof`, alignment, field offsets and sizes, `type_name()` and `LAYOUT_HASH`,
and that the slice aliases name the right classes. Only the standard library is used
(no iceoryx2 needed). Exits 0 when everything matches, 1 with one line per mismatch,
2 on bad arguments.
"""

import ctypes
import importlib.util
import json
import pathlib
import sys


def load_module(path: pathlib.Path):
    """Imports the generated module from `path` (a file or its directory)."""
    if path.is_dir():
        path = path / "aviary_msgs.py"
    spec = importlib.util.spec_from_file_location("aviary_msgs", path)
    if spec is None or spec.loader is None:
        raise ImportError(f"cannot import {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def check_message(module, msg: dict) -> list:
    """Mismatches between the class for `msg` and `msg` (empty when they agree)."""
    name = msg["name"]
    cls = getattr(module, name, None)
    if not (isinstance(cls, type) and issubclass(cls, ctypes.Structure)):
        return [f"{name}: no ctypes.Structure class"]
    errors = []

    def expect(what, got, want):
        if got != want:
            errors.append(f"{name}: {what} is {got!r}, expected {want!r}")

    expect("ctypes.sizeof", ctypes.sizeof(cls), msg["size"])
    expect("ctypes.alignment", ctypes.alignment(cls), msg["align"])
    expect("type_name()", cls.type_name(), msg["type_name"])
    expect("LAYOUT_HASH", cls.LAYOUT_HASH, int(msg["layout_hash"]))
    expect("LAYOUT_HASH (hex)", cls.LAYOUT_HASH, int(msg["layout_hash_hex"], 16))
    expect("SIZE", cls.SIZE, msg["size"])
    expect(
        "field names", [f[0] for f in cls._fields_], [f["name"] for f in msg["fields"]]
    )
    for field in msg["fields"]:
        descriptor = getattr(cls, field["name"], None)
        if descriptor is None:
            continue  # reported by the field-name comparison
        expect(f"{field['name']}.offset", descriptor.offset, field["offset"])
        expect(f"{field['name']}.size", descriptor.size, field["size"])
        expect(f"{field['name']} unit", cls.UNITS.get(field["name"]), field["unit"])
    return errors


def check_slices(module, doc: dict) -> list:
    """Mismatches of the slice aliases (`CLOUD_ELEMENT`, `CLOUD_USER_HEADER`)."""
    errors = []
    for s in doc["slices"]:
        upper = s["name"].upper()
        for suffix, key in (("ELEMENT", "element"), ("USER_HEADER", "user_header")):
            alias = getattr(module, f"{upper}_{suffix}", None)
            got = alias.type_name() if alias is not None else None
            if got != s[key]:
                errors.append(f"{upper}_{suffix} is {got!r}, expected {s[key]!r}")
        if getattr(module, f"{upper}_TOPIC", None) != s["topic"]:
            errors.append(f"{upper}_TOPIC differs from {s['topic']!r}")
    return errors


def main(argv: list) -> int:
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    module = load_module(pathlib.Path(argv[1]))
    doc = json.loads(pathlib.Path(argv[2]).read_text(encoding="utf-8"))
    errors = []
    for msg in doc["messages"]:
        errors += check_message(module, msg)
    errors += check_slices(module, doc)
    classes = {cls.__name__ for cls in module.MESSAGES}
    names = {m["name"] for m in doc["messages"]}
    if classes != names:
        errors.append(f"MESSAGES lists {sorted(classes)}, the JSON {sorted(names)}")
    for e in errors:
        print(f"check_python_msgs: {e}", file=sys.stderr)
    print(
        f"check_python_msgs: {len(doc['messages'])} message classes, "
        f"{len(errors)} mismatches"
    )
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
