"""Atomic writes: a temp file in the target's folder, then rename, so a failed run never leaves
a half-written file or destroys an earlier result."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Iterator

from grasptool.errors import OutputError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def ensure_parent(path: Path) -> None:
    parent = path.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{path}: cannot create output directory {parent} ({exc.strerror})") from None
    if not os.access(parent, os.W_OK):
        raise OutputError(f"{path}: output directory {parent} is not writable")
    if path.is_dir():
        raise OutputError(f"{path}: is a directory, expected an output file name")


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside `path`; on success it replaces `path`, on error it is removed."""
    path = Path(path)
    ensure_parent(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual mode
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def write_bytes(path: str | Path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_text(path: str | Path, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))


def write_json(path: str | Path, obj, one_line: tuple[str, ...] = ()) -> None:
    """Indented JSON; the items of the top-level lists named in `one_line` one per line (a
    results file of thousands of records stays a third of the size and still diffs by record)."""
    if not one_line:
        write_text(path, json.dumps(obj, indent=2, sort_keys=False, allow_nan=False) + "\n")
        return
    parts = []
    for key, value in obj.items():
        if key in one_line and isinstance(value, list):
            items = ",\n".join("    " + json.dumps(v, allow_nan=False) for v in value)
            body = f"[\n{items}\n  ]" if value else "[]"
        else:
            body = json.dumps(value, indent=2, allow_nan=False).replace("\n", "\n  ")
        parts.append(f"  {json.dumps(key)}: {body}")
    write_text(path, "{\n" + ",\n".join(parts) + "\n}\n")
