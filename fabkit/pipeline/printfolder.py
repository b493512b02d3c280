"""A print's folder, prints/NAME/: its build record, its lock, whole-folder replacement, removal.

A folder fabkit published holds its build record, ``.fabkit-build.json``:
the stage keys the files were made from and each file's size and sha256.
Only such a folder is fabkit's to replace or remove; every other path under
prints/ (the committed README, a user's own folder, a symbolic link) is left
alone.

A new print replaces the old one as a whole: the files and the build record
are written into the sibling ``.NAME.fabkit-new/``, the old folder is renamed
to ``.NAME.fabkit-old/``, the new one to ``NAME/``, and the old folder is
removed. Files in the old folder that fabkit did
not write (a slicer's G-code, notes) are linked into the new one first, so
republishing never loses them. A build killed at any point leaves either the
old print or the new one, never a mix: :func:`recover` (run under the lock
before every replacement) puts the old folder back if the kill came between
the two renames, and removes what is left of an unfinished new folder. A
folder whose record is missing or does not match its files is republished.

Publishing and removal take an exclusive lock on ``prints/.NAME.lock``
(``fcntl.flock``), so two builds of the same print, even of different
variants, publish one after the other and the folder holds one of them whole.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import stat
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from fabkit.errors import OutputError, RecipeError

try:
    import fcntl
except ImportError:  # not POSIX: no lock; two builds of one print at once are then the user's to avoid
    fcntl = None  # type: ignore[assignment]  # mypy types an optional module's fallback as the module

#: The build record of a published folder.
RECORD = ".fabkit-build.json"
_NEW = ".fabkit-new"
_OLD = ".fabkit-old"


def new_folder(prints: Path, name: str) -> Path:
    return Path(prints) / f".{name}{_NEW}"


def old_folder(prints: Path, name: str) -> Path:
    return Path(prints) / f".{name}{_OLD}"


def lock_path(prints: Path, name: str) -> Path:
    return Path(prints) / f".{name}.lock"


def read_record(folder: Path) -> dict | None:
    """The folder's build record, ``{"keys": {stage: key}, "files": {name: {"size", "sha256"}}}``.

    None when there is none or it is not of that shape (unreadable, an older
    fabkit's list of names, any other JSON): the folder is then republished.
    """
    try:
        return _valid_record(json.loads((Path(folder) / RECORD).read_bytes()))
    except (OSError, ValueError):
        return None


def _valid_record(record) -> dict | None:
    if not isinstance(record, dict) or not isinstance(record.get("keys"), dict):
        return None
    files = record.get("files")
    if not isinstance(files, dict) or not files:
        return None
    for fname, entry in files.items():
        if not _plain_name(fname) or not isinstance(entry, dict):
            return None
        if not isinstance(entry.get("size"), int) or not isinstance(entry.get("sha256"), str):
            return None
    return record


def has_record(folder: Path) -> bool:
    """Whether ``folder`` is a real folder (not a link) holding a build record: one fabkit published."""
    folder = Path(folder)
    return folder.is_dir() and not folder.is_symlink() and (folder / RECORD).is_file()


def require_publishable(prints: Path, name: str, writes: set[str]) -> None:
    """Raise OutputError unless a print can replace prints/NAME: it is missing, a folder fabkit
    published, or a folder of the user's that holds none of the files ``writes`` names.

    Checked before any stage runs (a link or a file there would otherwise stop the build at its
    very end), and again under the lock: a user's own ``NAME.stl`` in a folder fabkit never
    published is not overwritten.
    """
    folder = Path(prints) / name
    if folder.is_symlink():
        raise OutputError(folder, "it is a symbolic link: fabkit replaces a print's folder as a whole, and does not write through links")
    if not os.path.lexists(folder):
        return
    if not folder.is_dir():
        raise OutputError(folder, "is a file, not a folder")
    if has_record(folder):
        return
    clash = sorted(f for f in writes if os.path.lexists(folder / f))
    if clash:
        shown = ", ".join(clash[:3]) + (f" and {len(clash) - 3} more" if len(clash) > 3 else "")
        raise OutputError(
            folder, f"it holds {shown}, which fabkit did not publish (the folder has no {RECORD}): move {'it' if len(clash) == 1 else 'them'}, or build under another name (--set name=...)"
        )


def _plain_name(fname) -> bool:
    return isinstance(fname, str) and fname not in ("", ".", "..") and "/" not in fname and "\\" not in fname and fname != RECORD


def verify(folder: Path, keys: dict, read: str | None = None) -> tuple[str | None, bytes | None]:
    """Whether the folder holds the print of ``keys``, every file as recorded.

    The folder is opened once and its files read relative to it, so a build
    replacing it meanwhile cannot mix two prints into one answer.

    Returns
    -------
    why : str or None
        None when it does; else why not ("no build record", "tiny.stl is 84
        bytes, recorded 1284", ...).
    data : bytes or None
        The content of the recorded file ``read`` when ``why`` is None.
    """
    folder = Path(folder)
    if not os.path.lexists(folder):
        return "not published yet", None
    if folder.is_symlink() or not folder.is_dir():
        return f"{folder} is not a folder", None
    try:
        dir_fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError as exc:
        return f"{folder} cannot be read ({exc.strerror})", None
    try:
        try:
            record = _valid_record(json.loads(_read_at(dir_fd, RECORD)))
        except (OSError, ValueError):
            record = None
        if record is None:
            return "no build record", None
        if record["keys"] != keys:
            return "built from other stage results", None
        data = None
        for fname, entry in sorted(record["files"].items()):
            try:
                content = _read_at(dir_fd, fname)
            except FileNotFoundError:
                return f"{fname} is missing", None
            except OSError as exc:
                return f"{fname} cannot be read ({exc.strerror})", None
            if len(content) != entry["size"]:
                return f"{fname} is {len(content)} bytes, recorded {entry['size']}", None
            if hashlib.sha256(content).hexdigest() != entry["sha256"]:
                return f"{fname} differs from what was published (sha256)", None
            if fname == read:
                data = content
        return None, data
    finally:
        os.close(dir_fd)


def _read_at(dir_fd: int, fname: str) -> bytes:
    """The bytes of a regular file in the folder ``dir_fd`` (a link or a FIFO is refused, never waited on)."""
    fd = os.open(fname, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0), dir_fd=dir_fd)
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
            raise OSError(errno.EINVAL, "not a regular file")
        return fh.read()


@contextmanager
def locked(prints: Path, name: str) -> Iterator[None]:
    """Hold the exclusive lock of prints/NAME/ (waits for another build to finish publishing it)."""
    prints = Path(prints)
    path = lock_path(prints, name)
    try:
        prints.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
            if fcntl is None:
                break
            fcntl.flock(fd, fcntl.LOCK_EX)
            try:
                same = os.fstat(fd).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # removed by `fabkit clean` while we waited: lock the new file
    except OSError as exc:
        raise OutputError(exc.filename or path, exc) from None
    try:
        yield
    finally:
        os.close(fd)


def is_busy(prints: Path, name: str) -> bool:
    """Whether another build holds the lock of prints/NAME/ now (is publishing it)."""
    path = lock_path(Path(prints), name)
    if fcntl is None or not os.path.exists(path):
        return False
    try:
        fd = os.open(path, os.O_RDWR)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False
    finally:
        os.close(fd)  # closing drops the probe's own shared lock
    return False


def has_leftovers(prints: Path, name: str) -> bool:
    """Whether a killed publish left its new or old folder beside prints/NAME/."""
    return os.path.lexists(new_folder(prints, name)) or os.path.lexists(old_folder(prints, name))


def recover(prints: Path, name: str) -> list[str]:
    """Undo what a killed publish left (call with the lock held); returns what was done, for notes."""
    prints = Path(prints)
    folder, new, old = prints / name, new_folder(prints, name), old_folder(prints, name)
    done = []
    try:
        if os.path.lexists(old):
            if not os.path.lexists(folder):
                os.replace(old, folder)
                done.append(f"put back {folder}/ (a build was killed while replacing it)")
            else:
                _remove_tree(old)
        if os.path.lexists(new):
            _remove_tree(new)
            done.append(f"removed the unfinished {new.name}/ of a killed build")
        if folder.is_dir() and not folder.is_symlink():
            for tmp in folder.glob(".*.tmp"):  # per-file temporaries of an older fabkit
                tmp.unlink()
    except OSError as exc:
        raise OutputError(exc.filename or folder, exc) from None
    return done


def replace(prints: Path, name: str, files: list[tuple[str, bytes]], keys: dict, owned: set[str]) -> None:
    """Make prints/NAME/ hold exactly ``files`` (plus the files fabkit did not write), as a whole.

    Call with :func:`locked` held and after :func:`recover`.

    Parameters
    ----------
    files : (file name, content) pairs, in writing order.
    keys : the stage keys they were made from (the build record's ``keys``).
    owned : names fabkit writes in this folder besides ``files`` (outputs of
        other variants); such files in the old folder are not carried over.
    """
    prints = Path(prints)
    folder, new, old = prints / name, new_folder(prints, name), old_folder(prints, name)
    try:
        os.mkdir(new)
        for fname, data in files:
            _write(new / fname, data)
        # the files in writing order (the print first), as `fabkit build` lists them; in the new folder, so that
        # prints/NAME/ never holds fabkit's files without the record that says they are fabkit's
        record = {"keys": keys, "files": {f: {"size": len(d), "sha256": hashlib.sha256(d).hexdigest()} for f, d in files}}
        _write(new / RECORD, json.dumps(record, indent=1).encode())
        previous = folder.is_dir() and not folder.is_symlink()
        if previous:
            _carry_foreign(folder, new, {f for f, _ in files} | set(owned) | _recorded(folder) | {RECORD})
        _fsync_dir(new)
        if previous:
            os.replace(folder, old)
        os.replace(new, folder)
        _fsync_dir(prints)
        if previous:
            _remove_tree(old)
    except OSError as exc:
        if os.path.lexists(new):
            shutil.rmtree(new, ignore_errors=True)
        raise OutputError(exc.filename or folder, exc) from None


def remove(prints: Path, name: str) -> list[Path]:
    """``fabkit clean NAME``: remove the files fabkit published in prints/NAME/, and the folder when nothing else is in it.

    Raises
    ------
    RecipeError
        ``name`` is not a print's name, or prints/NAME is not a folder fabkit
        published (a file, a symbolic link, a folder without a build record).
    """
    prints = Path(prints)
    folder = prints / name
    if folder.is_symlink():
        raise RecipeError("fabkit clean", str(folder), "is a symbolic link; fabkit clean removes only folders it published")
    if not os.path.lexists(folder):
        return []
    if not folder.is_dir():
        raise RecipeError("fabkit clean", str(folder), "is a file, not a print folder fabkit published")
    if not has_record(folder):
        raise RecipeError("fabkit clean", str(folder), f"has no build record ({RECORD}): not a folder fabkit published, so it is left alone")
    with locked(prints, name):
        recover(prints, name)
        removed: list[Path] = []
        try:
            for fname in sorted(_recorded(folder)) + [RECORD]:
                path = folder / fname
                if path.is_file() or path.is_symlink():
                    path.unlink()
                    removed.append(path)
            if not any(folder.iterdir()):
                folder.rmdir()
                removed = [folder]
            lock_path(prints, name).unlink(missing_ok=True)
        except OSError as exc:
            raise OutputError(exc.filename or folder, exc) from None
    return [p for p in removed if p.name != RECORD]


def kept_files(folder: Path) -> list[str]:
    """What is left in a folder :func:`remove` did not remove (files fabkit did not write)."""
    folder = Path(folder)
    return sorted(p.name for p in folder.iterdir()) if folder.is_dir() and not folder.is_symlink() else []


def _recorded(folder: Path) -> set[str]:
    """The file names the folder's record lists; an older fabkit's record is a list of names."""
    try:
        record = json.loads((Path(folder) / RECORD).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return set()
    files = record.get("files") if isinstance(record, dict) else None
    if isinstance(files, (dict, list)):
        return {f for f in files if _plain_name(f)}
    return set()


def _carry_foreign(old: Path, new: Path, fabkits: set[str]) -> None:
    """Hard-link (or copy) into ``new`` what ``old`` holds that fabkit did not write."""
    for entry in sorted(old.iterdir()):
        if entry.name in fabkits or entry.name.endswith(".tmp"):
            continue
        target = new / entry.name
        if entry.is_dir() and not entry.is_symlink():
            shutil.copytree(entry, target, symlinks=True, copy_function=_link_or_copy)
        else:
            _link_or_copy(entry, target)


def _link_or_copy(src, dst) -> None:
    if os.path.islink(src):
        os.symlink(os.readlink(src), dst)
        return
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _write(path: Path, data: bytes) -> None:
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError as exc:
        if exc.errno not in (errno.EINVAL, errno.EBADF, errno.EACCES):
            raise
    finally:
        os.close(fd)


def _remove_tree(path: Path) -> None:
    if os.path.islink(path) or not os.path.isdir(path):
        os.unlink(path)
    else:
        shutil.rmtree(path)
