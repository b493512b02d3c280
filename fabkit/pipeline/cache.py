"""The content-addressed artifact store, ``.fabkit-cache/``.

``CACHE/<stage>/<key>.art`` holds a stage's artifact and ``<key>.json`` its
sidecar record: digest, size, run time and the stage's own timings. A record
per recipe (``CACHE/recipes/<name>.json``) remembers the keys, versions,
parameters and inputs of what was built last, for ``--explain``.

Whatever is read back is checked for its shape, not only for being JSON: a
record that is a list, or lacks its digest, counts as damaged and the entry
is rebuilt, instead of failing every build until it is deleted.
"""

from __future__ import annotations

import json
from pathlib import Path
from fabkit import __version__
from fabkit.artifact import Artifact, atomic_write_bytes, load, save
from fabkit.errors import CacheCorrupt, OutputError, RecipeError


class Cache:
    """The content-addressed artifact store."""

    def __init__(self, root: Path):
        self.root = Path(root)

    def paths(self, stage: str, key: str) -> tuple[Path, Path]:
        d = self.root / stage
        return d / f"{key}.art", d / f"{key}.json"

    def meta(self, stage: str, key: str) -> dict | None:
        """The entry's sidecar record if the entry is present, the record of the right shape and the artifact of its size, else None."""
        art, meta = self.paths(stage, key)
        try:
            info = json.loads(meta.read_bytes())
            size = art.stat().st_size
        except (OSError, ValueError):
            return None
        if not isinstance(info, dict) or not isinstance(info.get("digest"), str) or type(info.get("size")) is not int:
            return None
        if not isinstance(info.get("seconds"), (int, float, type(None))):
            info["seconds"] = None
        return info if size == info["size"] else None

    def exists_but_damaged(self, stage: str, key: str) -> bool:
        art, meta = self.paths(stage, key)
        return (art.exists() or meta.exists()) and self.meta(stage, key) is None

    def load(self, stage: str, key: str) -> Artifact:
        art, _ = self.paths(stage, key)
        meta = self.meta(stage, key)
        if meta is None:
            raise CacheCorrupt(f"{art}: missing or wrong size")
        artifact = load(art)
        timings = meta.get("timings")
        if isinstance(timings, dict):
            artifact.timings = {k: v for k, v in timings.items() if isinstance(v, (int, float))}
        return artifact

    def store(self, stage: str, key: str, artifact: Artifact, seconds: float) -> str:
        """Save the artifact and its sidecar record (digest, size, run time, the stage's own timings)."""
        art, meta = self.paths(stage, key)
        digest = save(artifact, art)
        record = {"digest": digest, "size": art.stat().st_size, "seconds": round(seconds, 3), "timings": artifact.timings, "fabkit": __version__}
        atomic_write_bytes(meta, json.dumps(record).encode())
        return digest

    def record_path(self, name: str) -> Path:
        return self.root / "recipes" / f"{name}.json"

    def last_record(self, name: str) -> dict:
        """What was built last of the recipe, by stage: ``{stage: {"key", "version", "params", "inputs"}}``.

        Entries of another shape are dropped (they only explain why a stage reruns).
        """
        try:
            record = json.loads(self.record_path(name).read_bytes())
        except (OSError, ValueError):
            return {}
        if not isinstance(record, dict):
            return {}
        return {
            stage: entry
            for stage, entry in record.items()
            if isinstance(entry, dict) and isinstance(entry.get("params", {}), dict) and isinstance(entry.get("inputs", {}), dict)
        }

    def write_record(self, name: str, record: dict[str, dict]) -> None:
        """Update the recipe's record with the stages resolved (``{stage: {"key", "version", "params", "inputs"}}``,
        :func:`fabkit.pipeline.engine.records`); nothing is written when it is unchanged."""
        old = self.last_record(name)
        merged = {**old, **record}
        if merged == old and self.record_path(name).is_file():
            return  # a build with nothing to do writes nothing: a read-only cache serves it
        atomic_write_bytes(self.record_path(name), json.dumps(merged, sort_keys=True, indent=1).encode())

    def remove(self) -> list[Path]:
        """``fabkit clean``: remove the cache folder, if it is one (every entry a stage's folder or the recipes' records).

        Raises
        ------
        RecipeError
            The folder is a link, a file, or holds what fabkit did not write
            (``--cache .`` must not empty a project).
        """
        import shutil

        from fabkit.stages import STAGE_NAMES

        root = self.root
        if root.is_symlink():
            raise RecipeError("fabkit clean", str(root), "is a symbolic link; remove the cache it points to yourself")
        if not root.exists():
            return []
        if not root.is_dir():
            raise RecipeError("fabkit clean", str(root), "is a file, not a fabkit cache")
        # what fabkit writes there: a folder per stage, the recipes' records, and (killed) write probes
        foreign = sorted(
            e.name
            for e in root.iterdir()
            if not e.name.startswith(".fabkit-probe-") and (e.name not in (*STAGE_NAMES, "recipes") or not e.is_dir() or e.is_symlink())
        )
        if foreign:
            shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            raise RecipeError("fabkit clean", str(root), f"holds {shown}, which fabkit did not write: not a fabkit cache, so it is left alone")
        try:
            shutil.rmtree(root)
        except OSError as exc:
            raise OutputError(exc.filename or root, exc) from None
        return [root]
