"""Artifacts: what a stage returns and the runner caches.

An artifact is a set of named numpy arrays plus a JSON-able ``info`` dict.
On disk it is one file: a magic line, a JSON header (info, the arrays' dtype,
shape and offset, and the sha256 of the payload), then the raw array bytes.
The format is deterministic (the same artifact gives the same bytes), so
digests identify content, and :func:`load` notices a truncated or altered
file by its digest.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fabkit.errors import CacheCorrupt, OutputError

MAGIC = b"FABKIT-ARTIFACT 1\n"

_UMASK = os.umask(0)
os.umask(_UMASK)


@dataclass
class Artifact:
    """Named arrays plus a JSON-able info dict.

    ``timings`` holds the wall-clock figures of the run that made it (seconds
    by name). They are not part of its bytes or its digest: two runs of a stage
    on the same input give the same artifact however long each took, so the
    stages after it keep their cache keys. The cache keeps them in the entry's
    sidecar record.

    ``transient``, when set, says why the artifact was made despite a
    passing fault (a picture that could not be rendered): the build uses
    it, but it is not cached, so the next build makes it again instead of
    serving the fault as current. Like the timings, it is not part of the
    bytes.
    """

    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    info: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    transient: str = ""


def take_timings(art: Artifact, *keys: str) -> Artifact:
    """Move the wall-clock figures ``keys`` from ``art.info`` to ``art.timings``; returns ``art``."""
    for key in keys:
        if key in art.info:
            art.timings[key] = art.info.pop(key)
    return art


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and no spaces: the same data gives the same text."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=_json_default, allow_nan=True)


def to_bytes(art: Artifact) -> bytes:
    specs = []
    chunks = []
    offset = 0
    for name in sorted(art.arrays):
        a = np.ascontiguousarray(art.arrays[name])
        if a.dtype == object:
            raise TypeError(f"artifact array {name!r} has dtype object")
        raw = a.tobytes()
        specs.append({"name": name, "dtype": a.dtype.str, "shape": list(a.shape), "offset": offset, "nbytes": len(raw)})
        chunks.append(raw)
        offset += len(raw)
    payload = b"".join(chunks)
    info_text = canonical_json(art.info)
    header = canonical_json(
        {
            "arrays": specs,
            "info": json.loads(info_text),
            "payload_sha256": hashlib.sha256(payload).hexdigest(),
            "info_sha256": hashlib.sha256(info_text.encode()).hexdigest(),
        }
    ).encode()
    return MAGIC + len(header).to_bytes(8, "little") + header + payload


def from_bytes(data: bytes, source: str = "artifact") -> Artifact:
    if not data.startswith(MAGIC) or len(data) < len(MAGIC) + 8:
        raise CacheCorrupt(f"{source}: not a fabkit artifact")
    pos = len(MAGIC)
    n = int.from_bytes(data[pos : pos + 8], "little")
    pos += 8
    try:
        header = json.loads(data[pos : pos + n])
    except (ValueError, UnicodeDecodeError) as exc:
        raise CacheCorrupt(f"{source}: unreadable header ({exc})") from None
    payload = data[pos + n :]
    if hashlib.sha256(payload).hexdigest() != header.get("payload_sha256"):
        raise CacheCorrupt(f"{source}: payload digest mismatch (truncated or altered)")
    info = header["info"]
    if hashlib.sha256(canonical_json(info).encode()).hexdigest() != header.get("info_sha256"):
        raise CacheCorrupt(f"{source}: info digest mismatch")
    arrays = {}
    for spec in header["arrays"]:
        raw = payload[spec["offset"] : spec["offset"] + spec["nbytes"]]
        arrays[spec["name"]] = np.frombuffer(raw, dtype=np.dtype(spec["dtype"])).reshape(spec["shape"]).copy()
    return Artifact(arrays=arrays, info=info)


def digest(art: Artifact) -> str:
    """sha256 of the artifact's canonical bytes."""
    return hashlib.sha256(to_bytes(art)).hexdigest()


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the new one, never a part.

    The bytes go to a temporary file in the same folder, are flushed to disk,
    and the file is renamed over ``path``. A failure to write (read-only,
    full, a file where the folder should be) raises
    :class:`~fabkit.errors.OutputError` naming the path and the reason.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise OutputError(exc.filename or path, exc) from None
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes 0600; outputs get the user's usual mode
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise OutputError(path, exc) from None  # a full disk, a quota: the environment's, not a bug
        raise


def save(art: Artifact, path: Path) -> str:
    """Write an artifact atomically; returns its digest."""
    data = to_bytes(art)
    atomic_write_bytes(path, data)
    return hashlib.sha256(data).hexdigest()


def load(path: Path) -> Artifact:
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise CacheCorrupt(f"{path}: {exc.strerror}") from None
    return from_bytes(data, str(path))


#: A stage whose outputs are files (a target other than ``print``: ``paper``, ``crochet``) carries
#: them in its artifact as uint8 arrays named ``file/<name>``, its ``report.json`` section as the info;
#: publishing writes them as ``NAME-<name>`` beside the print without knowing what they are.
PREFIX = "file/"


def files_artifact(files: dict[str, bytes], report: dict) -> Artifact:
    """An artifact holding ``files`` (name -> bytes) and ``report`` (the target's report section) as info."""
    arrays = {PREFIX + name: np.frombuffer(data, dtype=np.uint8).copy() for name, data in files.items()}
    return Artifact(arrays=arrays, info={"report": report, "files": sorted(files)})


def artifact_files(art: Artifact) -> list[tuple[str, bytes]]:
    """The ``(name, bytes)`` files of a :func:`files_artifact`, in name order."""
    return [(name, art.arrays[PREFIX + name].tobytes()) for name in art.info.get("files", [])]
