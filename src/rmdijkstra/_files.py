"""Writing a result's files without losing anything: whole or not at all, and never over the file read.

``write_atomically`` writes to a temporary file in the target's own folder and
moves it into place with :func:`os.replace`, so that a write that fails (a
full disk, an interrupt) leaves the previous file as it was, never a truncated
one. ``same_file`` compares two paths as the operating system does: by device
and inode where both exist (hard links, symbolic links, ``./x`` and ``x``),
else by their resolved absolute paths.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat

from .errors import InvalidValueError

__all__ = ["write_atomically", "same_file", "as_file_name"]

# Permissions of a new file before the umask, as open() gives them.
_NEW_FILE_MODE = 0o666
# Random bytes in a temporary file's name, so that two writers never share one.
_TOKEN_BYTES = 6


def as_file_name(path, name: str = "path") -> str:
    """``path`` (str or path-like) as a str; an InvalidValueError naming ``name`` otherwise (as it always was)."""
    try:
        text = os.fspath(path)
    except TypeError:
        raise InvalidValueError(
            f"{name} must be a file name (str or path-like), got {type(path).__name__} {path!r:.60}"
        ) from None
    if isinstance(text, bytes):
        raise InvalidValueError(f"{name} must be a str file name, got bytes {text!r:.60}")
    return text


def same_file(first, second) -> bool:
    """Whether two paths name one file: ``os.path.samefile`` where both exist, else their resolved paths."""
    try:
        return os.path.samefile(first, second)
    except OSError:  # one of them does not exist (yet): where it would be
        return os.path.normcase(os.path.realpath(first)) == os.path.normcase(os.path.realpath(second))


def write_atomically(path, data: str | bytes, *, name: str = "path") -> None:
    """Write ``data`` (text as UTF-8) to ``path`` whole, or leave what was there untouched.

    A symbolic link is written through (its target is replaced); an existing
    regular file keeps its permissions, but is a new file: another hard link
    to it keeps the earlier content. What is not a regular file (a device
    such as ``/dev/null``, a named pipe) is written directly: it cannot be
    replaced, only written to.

    Raises
    ------
    InvalidValueError
        Naming ``name`` and the path, where it cannot be written or is not a str or path-like.
    """
    given = as_file_name(path, name)
    payload = data.encode("utf-8") if isinstance(data, str) else bytes(data)
    target = os.path.realpath(given)
    try:
        try:
            mode = os.stat(target).st_mode
        except FileNotFoundError:
            mode = None
        if mode is not None and not stat.S_ISREG(mode):
            with open(target, "wb") as file:
                file.write(payload)
            return
        folder, base = os.path.split(target)
        temporary = os.path.join(folder, f".{base}.{secrets.token_hex(_TOKEN_BYTES)}.tmp")
        descriptor = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, _NEW_FILE_MODE)
        try:
            with os.fdopen(descriptor, "wb") as file:
                file.write(payload)
                file.flush()
                os.fsync(file.fileno())
            if mode is not None:
                os.chmod(temporary, stat.S_IMODE(mode))
            os.replace(temporary, target)
        except BaseException:  # a failed or interrupted write leaves no temporary file behind
            with contextlib.suppress(OSError):
                os.unlink(temporary)
            raise
    except OSError as error:
        raise InvalidValueError(f"{name} {given!r}: cannot write it ({error.strerror or error})") from None
