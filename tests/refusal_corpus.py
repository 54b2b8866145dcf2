"""What every case of the refusal corpus asserts (tests/refusals/test_*.py).

A bad input (a file, an argument, a value) is refused:

* with the exit status or the exception type the entry point documents;
* by a message of at most :data:`MAX_LINES` lines that names the key, the
  file or the argument at fault (and no traceback);
* with nothing written under the final output names.
"""
from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: A refusal's message fits in this many lines.
MAX_LINES = 3


def message_lines(text):
    return [line for line in text.splitlines() if line.strip()]


def check_message(text, names):
    """The message has at most MAX_LINES non-blank lines, no traceback, and contains every string of ``names``."""
    lines = message_lines(text)
    assert lines, "no message"
    assert len(lines) <= MAX_LINES, f"{len(lines)} lines:\n{text}"
    assert "Traceback" not in text, text
    for name in names:
        assert str(name) in text, f"{name!r} not named in:\n{text}"


def check_not_written(outputs):
    for path in outputs:
        assert not os.path.exists(path), f"{path} was written"


def refused_call(function, exception, names, outputs=()):
    """``function()`` raises ``exception`` with a short message naming ``names``; nothing at ``outputs``."""
    with pytest.raises(exception) as info:
        function()
    check_message(str(info.value), names)
    check_not_written(outputs)
    return info.value


def refused_main(main, argv, names, outputs=(), status=2):
    """``main(argv)`` (a script's or the CLI's) exits with ``status`` and a short stderr naming ``names``."""
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exit_:     # argparse
            code = exit_.code
    check_message(stderr.getvalue(), names)
    assert code == status, f"exit status {code}, expected {status}:\n{stderr.getvalue()}"
    check_not_written(outputs)
    return stderr.getvalue()


def refused_process(args, names, outputs=(), status=2, cwd=ROOT, timeout=600, env=None):
    """``python args...`` run in a process exits with ``status`` and a short stderr naming ``names``."""
    done = subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env=env)
    check_message(done.stderr, names)
    assert done.returncode == status, f"exit status {done.returncode}, expected {status}:\n{done.stderr}"
    check_not_written(outputs)
    return done.stderr


def script_main(name):
    """The ``main`` of ``workflow/scripts/<name>.py``, imported as a module."""
    import importlib.util

    path = os.path.join(ROOT, "workflow", "scripts", f"{name}.py")
    spec = importlib.util.spec_from_file_location(f"workflow_script_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main


@contextlib.contextmanager
def small_file_system(size="64k"):
    """A tmpfs of ``size`` mounted on a fresh folder (skips the test with the reason where mounting is refused)."""
    import tempfile

    folder = tempfile.mkdtemp(prefix="full-disk-")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", folder],
                          capture_output=True, text=True)
    if done.returncode != 0:
        os.rmdir(folder)
        pytest.skip(f"a small tmpfs cannot be mounted here: {done.stderr.strip() or done.returncode}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", folder], capture_output=True)
        os.rmdir(folder)


@contextlib.contextmanager
def read_only_folder():
    """A folder on a read-only file system (a tmpfs remounted read-only; skipped where mounting is refused)."""
    with small_file_system("64k") as folder:
        done = subprocess.run(["mount", "-o", "remount,ro", folder], capture_output=True, text=True)
        if done.returncode != 0:
            pytest.skip(f"a tmpfs cannot be remounted read-only here: {done.stderr.strip()}")
        yield folder
