"""Atomic file writes: write a temporary file beside the target, then rename it into place.

``os.replace`` is atomic on POSIX, so whoever reads the target (a resumed study, a second
study writing into the same folder, a viewer) sees the old file or the new one, never half
of one. Every writer of the study goes through here: JSON rows and tables, EXR and PNG
images, matplotlib figures.

Temporary files are named ``.<target name>.<8 characters>.part`` (``TEMP_NAME``) so that a
run killed mid-write leaves only names that the study recognises and cleans up
(``ResultStore.remove_stale_temporaries``). They are created like ``open()`` creates files,
mode 0666 less the user's umask (``tempfile.mkstemp`` would make them 0600, and the rename
would keep that), so outputs can be read by whoever may read the user's other files.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
from pathlib import Path

TEMP_SUFFIX = ".part"
# Also matches the names tempfile.mkstemp gave before (8 characters of [a-z0-9_]).
TEMP_NAME = re.compile(r"^\..+\.[a-z0-9_]{8}\.part$")


def _create_temp(path: Path) -> Path:
    """A new empty temporary file for ``path``, in its directory, mode 0666 & ~umask."""
    while True:
        tmp = path.parent / f".{path.name}.{secrets.token_hex(4)}{TEMP_SUFFIX}"
        try:
            os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
            return tmp
        except FileExistsError:     # another writer drew the same name: draw again
            continue


@contextlib.contextmanager
def replacing(path):
    """Yield a temporary path to write ``path``'s new content to (by any writer, e.g. a
    library that takes a file name); on success it is synced and renamed onto ``path``, on
    any error (or interrupt) it is removed and ``path`` is left as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _create_temp(path)
    try:
        yield tmp
        with open(tmp, "rb+") as f:     # on disk before the rename makes it visible
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_bytes(path, data: bytes) -> Path:
    with replacing(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text(path, text: str) -> Path:
    return write_bytes(path, text.encode())


def probe_writable(folder) -> None:
    """Create ``folder`` (and its parents) and write and remove a probe file in it; the
    OSError of whatever fails. The probe is a temporary file of its own (``TEMP_NAME``,
    ``.write-test.<8 hex>.part``, created exclusively): two processes probing one folder
    at once (two studies started into it together) never remove each other's probe, and
    one left by a process killed in between is a stale temporary that the study removes."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    probe = _create_temp(folder / "write-test")
    try:
        probe.write_text("ok")
    finally:
        probe.unlink()
