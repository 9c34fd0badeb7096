"""Atomic file replacement: write to a temporary file next to the target, then rename it onto
the target, so that a reader (or a crash) never sees a half-written file.

The temporary lives in the target's directory (``os.replace`` is atomic only within one file
system) and is named ``.{name}.tmp-{pid}-{random}{suffix}``, hidden on POSIX.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text"]


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_directory(directory: Path) -> None:
    """Persist a rename (POSIX); best effort, since not every platform can open a directory."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _remove_quietly(path: Path) -> None:
    try:
        path.unlink()
    except FileNotFoundError:
        pass
    except OSError:
        pass  # the original error matters more than a leftover temporary


@contextmanager
def atomic_path(path: str | os.PathLike[str], *, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success move it onto ``path`` atomically.

    The body must create and write the file at the yielded path (which does not exist yet, so
    the file gets the ordinary permissions of a new file). On normal exit the temporary is
    fsynced and ``os.replace``d onto ``path``; on an exception (any ``BaseException``) it is
    removed and the exception re-raised, and the old file at ``path``, if any, stays untouched.

    Args:
        path: the final file.
        suffix: appended to the temporary's name, for writers that pick the format from the
            extension (e.g. ``".usdc"``).

    Raises:
        FileNotFoundError: the directory of ``path`` does not exist.
        IsADirectoryError: ``path`` is a directory.
        OSError: the body did not create the temporary file, or the rename failed.
    """
    target = Path(path)
    directory = target.parent
    if not directory.is_dir():
        raise FileNotFoundError(
            f"{target}: cannot write, the directory {directory} does not exist"
        )
    if target.is_dir():
        raise IsADirectoryError(f"{target}: is a directory, not a file")
    temporary = directory / f".{target.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}{suffix}"
    try:
        yield temporary
        if not temporary.is_file():
            raise OSError(f"{target}: nothing was written (the temporary {temporary} is missing)")
        _fsync_file(temporary)
        os.replace(temporary, target)
    except OSError as exc:
        _remove_quietly(temporary)
        if exc.errno is not None and exc.filename in (None, str(temporary), temporary):
            # name the file the user knows, not the temporary (a full disk while writing)
            raise OSError(exc.errno, exc.strerror or str(exc), str(target)) from exc
        raise
    except BaseException:
        _remove_quietly(temporary)
        raise
    _fsync_directory(directory)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Replace the file at ``path`` with ``data`` atomically (see ``atomic_path``)."""
    with atomic_path(path) as temporary, open(temporary, "wb") as stream:
        stream.write(data)


def atomic_write_text(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> None:
    """Replace the file at ``path`` with ``text`` atomically, encoded as ``encoding``.

    Newlines are written as they are in ``text`` (no platform translation).
    """
    atomic_write_bytes(path, text.encode(encoding))
