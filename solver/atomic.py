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
