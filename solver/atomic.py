"""Atomic output: a file has its final name only once it is complete.

Every writer of the project goes through :func:`atomic_output`, so an
interrupted job (SIGKILL, a full disk, an exception) leaves at most a
``<name>.part`` file, never a truncated file that looks complete; Snakemake
then reruns the job because its output is missing.
"""
from __future__ import annotations

import contextlib
import os


@contextlib.contextmanager
def atomic_output(path, suffix=".part"):
    """Yield a temporary path next to ``path``; it is renamed to ``path`` only if the block ends without error."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    partial = path + suffix
    try:
        yield partial
        os.replace(partial, path)
    finally:
        if os.path.exists(partial):
            os.remove(partial)


def write_text(path, text):
    """Write ``text`` to ``path`` atomically."""
    with atomic_output(path) as partial:
        with open(partial, "w") as fh:
            fh.write(text)


class OutputPathError(OSError):
    """An output path that cannot be written: its message names the path and the error, in one line."""

    def __init__(self, path, reason):
        self.path, self.reason = path, reason
        super().__init__(f"{path}: cannot write here ({reason})")


#: Free space kept beyond an output's expected size (a run's other files, the file system's own blocks).
FREE_SPACE_MARGIN = 2.0


def check_output_file(path, expected_bytes=0):
    """Check, before anything is computed, that a file can be written at ``path`` (atomically, via ``path.part``).

    The parent folder is created; ``path`` must not be a folder; a probe
    file ``path.part`` is created, written and removed (so a read-only file
    system, a file where a folder is needed, or /proc are found now); the
    file system must have ``FREE_SPACE_MARGIN`` x ``expected_bytes`` free.
    Raises :class:`OutputPathError` naming the path; an existing file at
    ``path`` is left as it is (it is replaced only when the new one is complete).
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as err:
        raise OutputPathError(path, f"its folder cannot be created: {err.strerror or err}") from None
    if os.path.isdir(path):
        raise OutputPathError(path, "it is a folder, a file is needed")
    probe = path + ".part"
    try:
        with open(probe, "wb") as fh:
            fh.write(b"\0" * 4096)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as err:
        raise OutputPathError(path, err.strerror or str(err)) from None
    finally:
        if os.path.lexists(probe):
            try:
                os.remove(probe)
            except OSError:
                pass
    _check_free_space(path, folder, expected_bytes)
    return path


def check_output_folder(folder, expected_bytes=0):
    """Check that files can be written in the folder ``folder`` (created if missing); :class:`OutputPathError`."""
    folder = os.fspath(folder)
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise OutputPathError(folder, "it is a file, a folder is needed")
    check_output_file(os.path.join(folder, ".write-check"), expected_bytes)
    return folder


def _check_free_space(path, folder, expected_bytes):
    if expected_bytes <= 0:
        return
    stats = os.statvfs(folder)
    free = stats.f_bavail * stats.f_frsize
    if free < FREE_SPACE_MARGIN * expected_bytes:
        raise OutputPathError(path, f"{free / 1e6:.3g} MB free, {FREE_SPACE_MARGIN:g} x the expected "
                                    f"{expected_bytes / 1e6:.3g} MB needed")
