"""Result folders that are whole: written under a temporary name, swapped into place in one rename,
locked against a second writer, and never put over a folder this tool did not write.

- :func:`result_folder` (``panto simulate``, ``validate --out``, ``receptance``): every file goes
  into a staging folder beside the target; on success the staging folder replaces the target in
  one atomic exchange (``renameat2(RENAME_EXCHANGE)`` on Linux), so the target is always the
  previous run's or this run's, never a mix, and files of an earlier run with other speeds do not
  linger. Where the file system cannot exchange, two renames do it, and between them the target
  is briefly absent (never a mix: the previous folder is moved aside whole, then this one in); an
  ``.old-*`` folder a kill left there is removed by the next run. A run that fails or is killed leaves the target untouched (and
  at most a hidden staging folder, removed by the next run).
- :func:`locked` (studies, which grow their folder step by step and resume): one writer at a
  time; a second gets a clear error naming the holder.
- A folder that exists but holds no ``.pantocli`` marker (someone's own files) is never replaced.
- Files and folders get the usual permissions (``0666`` / ``0777`` less the umask): the temporary
  files behind atomic writes are created private (``0600``) and are opened up on rename.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import fcntl
import json
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from pantocli.errors import ConfigError
from pantocli.io.writers import public, umask, write_json

MARKER = ".pantocli"


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (22, 38, 95):   # EINVAL / ENOSYS / EOPNOTSUPP: the file system cannot exchange
        return False
    raise OSError(err, os.strerror(err), str(b))


def is_ours(folder: Path) -> bool:
    return (folder / MARKER).is_file()


def check_target(target: Path, what: str) -> None:
    """Refuse a target that exists and is not an empty folder or one of ours."""
    if target.exists() and not target.is_dir():
        raise ConfigError(f"{what} {target}: is a file, not a folder")
    if target.is_dir() and any(target.iterdir()) and not is_ours(target):
        raise ConfigError(f"{what} {target}: the folder exists and was not written by panto (no {MARKER} "
                          "marker): give a new or empty folder")


@contextlib.contextmanager
def locked(target: Path, what: str = "--out") -> Iterator[None]:
    """Hold ``<parent>/.<name>.lock`` while writing ``target``; refuse when another run holds it.

    The lock file is removed when the run ends (it is not left beside the user's folder). Removing
    a lock file races with a run that opened it just before: so a run that got the lock checks
    that the path still names the file it locked, and starts again if it does not."""
    target.parent.mkdir(parents=True, exist_ok=True)
    lock = target.parent / f".{target.name}.lock"
    for _ in range(100):
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666 & ~umask())
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip() or "another process"
            os.close(fd)
            raise ConfigError(f"{what} {target}: another panto run is writing this folder ({holder}); wait "
                              "for it to finish or give another folder") from None
        try:
            same = os.stat(lock).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)              # the holder removed it as we opened it: take the new one
    else:
        raise ConfigError(f"{what} {target}: could not take the lock {lock}")
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()}".encode(), 0)
        yield
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(lock)       # while still holding it: a later run creates a fresh one
        os.close(fd)


def write_marker(folder: Path, info: dict[str, Any]) -> None:

    write_json(folder / MARKER, {"tool": "pantocli", "written": datetime.now(UTC).isoformat(timespec="seconds"),
                                 **info})


@contextlib.contextmanager
def result_folder(target: Path | str, info: dict[str, Any], what: str = "--out") -> Iterator[Path]:
    """Stage a whole result folder and swap it into place (see the module docstring).

    ``info`` goes into the folder's marker (what wrote it, from which config). Yields the staging
    folder to write into.
    """
    target = Path(target)
    check_target(target, what)
    with locked(target, what):
        for pattern in (f".{target.name}.staging-*", f".{target.name}.old-*"):
            for old in target.parent.glob(pattern):
                shutil.rmtree(old, ignore_errors=True)   # left by a run that was killed
        stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.staging-", dir=target.parent))
        try:
            public(stage, directory=True)
            yield stage
            write_marker(stage, info)
            _pause_before_swap(stage)
            if target.is_dir() and _exchange(stage, target):
                shutil.rmtree(stage)                  # now holds the previous run's folder
            else:
                if target.is_dir():
                    trash = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
                    os.rename(target, trash / "x")
                    os.rename(stage, target)
                    shutil.rmtree(trash, ignore_errors=True)
                else:
                    os.rename(stage, target)
        except BaseException:
            shutil.rmtree(stage, ignore_errors=True)
            raise


SWAP_PAUSE_ENV = "PANTOCLI_TEST_PAUSE_BEFORE_SWAP"


def _pause_before_swap(stage: Path) -> None:
    """A test hook: with ``PANTOCLI_TEST_PAUSE_BEFORE_SWAP=FILE`` in the environment, announce the
    whole staging folder by creating FILE and wait 2 s before the swap, so that a test can kill
    the run at exactly that moment (``tests/validation/test_result_folders.py``). Unset, nothing."""
    flag = os.environ.get(SWAP_PAUSE_ENV)
    if flag:
        Path(flag).write_text(str(stage))
        time.sleep(2.0)


def marker_info(folder: Path) -> dict[str, Any]:
    try:
        return json.loads((folder / MARKER).read_text())
    except (OSError, ValueError):
        return {}
