"""Writing artifacts safely (a failure never leaves half a file, and files get normal permissions, and one
writer at a time), and naming a file by its content."""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
from pathlib import Path

from lerobot_get.errors import LerobotGetError


def umask() -> int:
    """The process's file-mode creation mask, read without changing it.

    Returns:
        The mask (e.g. 0o022): permission bits new files do not get.
    """
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write a file whole or not at all: via a temp file in the same folder, renamed into place.

    A crash or a full disk leaves the old file (or none), never half of the new one; the new file gets
    the mode a plain ``open`` would give it (0666 less the umask), not ``mkstemp``'s 0600.

    Args:
        path: the file to write; its folder must exist.
        data: text (written in text mode) or bytes.

    Raises:
        OSError: the write failed; the error names ``path``, not the temp file, and the temp file is gone.
    """
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}-", dir=path.parent)
    except OSError as e:  # name the file the user asked for, not the temp file
        raise OSError(e.errno, e.strerror, str(path)) from None
    try:
        with os.fdopen(fd, "wb" if isinstance(data, bytes) else "w") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~umask())  # mkstemp makes 0600
        os.replace(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise OSError(e.errno, e.strerror, str(path)) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def folder_sha256(root: Path, metadata: tuple[str, ...] = ("meta",), listed: tuple[str, ...] = ("data",)) -> str:
    """A folder's identity, cheap enough for a dataset of gigabytes.

    Args:
        root: the folder (e.g. a LeRobot dataset root).
        metadata: sub-folders whose files count by path, size and every byte.
        listed: sub-folders whose files count by path and size only (a dataset's parquet data is named
            by its metadata, and hashing gigabytes is slow).

    Returns:
        Hex SHA-256 over those files, in sorted path order (missing sub-folders count as empty).
    """
    digest = hashlib.sha256()
    for sub, full in [(s, True) for s in metadata] + [(s, False) for s in listed]:
        for path in sorted(p for p in (root / sub).rglob("*") if p.is_file()):
            digest.update(f"{path.relative_to(root)}\0{path.stat().st_size}\0".encode())
            if full:
                digest.update(path.read_bytes())
    return digest.hexdigest()


def file_sha256(path: Path) -> str:
    """Which weights a dataset or a kept score was made with.

    Args:
        path: the file (e.g. a checkpoint's ``model.safetensors``).

    Returns:
        Hex SHA-256 of its bytes.
    """
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@contextlib.contextmanager
def writer_lock(out: str | Path):
    """Hold the lock of output ``out`` (a folder being made or added to) while inside; a second writer is
    refused at once.

    The lock is ``filelock``'s (an OS lock on the hidden ``.<name>.lock`` beside ``out``): the OS drops it
    when the holder ends however it ends (SIGKILL too), so no stale lock ever needs deleting by hand.

    Args:
        out: the output folder or file; its parent is created if missing.

    Raises:
        LerobotGetError: another process holds the lock (one line naming ``out`` and the lock file).
    """
    import filelock

    out = Path(out)
    path = out.parent / f".{out.name}.lock"
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        lock = filelock.FileLock(path, timeout=0)
        lock.acquire()
    except filelock.Timeout:
        raise LerobotGetError(f"{out} is being written by another process (it holds {path}): "
                              "wait for it to finish, or choose another --out") from None
    try:
        yield
    finally:
        lock.release()
