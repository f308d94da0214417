"""Run storage: where a sweep's directory lives when its workers share no filesystem.

A sweep's location is a local path (the default: runs write there in place, as they always
have) or a URI of any fsspec filesystem (``file://``, ``s3://``, ``gs://``, ``memory://`` …;
where installed, ``pyarrow.fs`` serves the schemes fsspec has no package for, such as
``s3://`` without s3fs, as for Ray Tune's ``storage_path``). With a URI, a worker trains in a
local scratch copy of the run directory (``scratch_dir``) and syncs it to the URI at every
checkpoint (and progress.csv every ``PROGRESS_S`` between them) and at the end,
``summary.json`` last, so the storage never holds a summary without the files it describes. A retried run, on any node, starts from the synced copy and resumes from its last
checkpoint (``pead.learn.run.Run``), bit-identically. ``mirror`` brings a stored sweep back
for ``pead report``.

This module moves files only: what they hold is ``pead.learn.rundir.RunDir``'s business."""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import socket
import sys
import tempfile
import threading
import time
import uuid
from pathlib import Path
from typing import Any, Iterator

from pead.errors import ConfigError
from pead.learn.rundir import RunDir, RunSettings

#: Seconds between looks at a training run's checkpoint (a sync follows each new one).
POLL_S = 0.2
#: Seconds between syncs of a training run's progress.csv alone, between checkpoints (what
#: ``pead tune``'s pruner reads on Ray).
PROGRESS_S = 2.0
#: In-process filesystems: no other process (a worker, a Ray task) sees what they hold.
PROCESS_LOCAL = frozenset({"memory"})


def is_uri(location: str | Path) -> bool:
    """Whether a sweep location is a URI (``scheme://…``) rather than a local path."""
    return "://" in str(location)


def _filesystem(uri: str) -> tuple[Any, str]:
    try:
        import fsspec
    except ImportError:
        raise ConfigError(f"storage {uri}: a URI needs fsspec: pip install 'pead[ray]'") from None
    try:
        return fsspec.core.url_to_fs(uri)
    except (ImportError, ValueError) as e:
        try:  # pyarrow (ray[data], ray[tune]) has S3, GCS and HDFS without fsspec's extra packages
            import pyarrow.fs
            from fsspec.implementations.arrow import ArrowFSWrapper

            fs, root = pyarrow.fs.FileSystem.from_uri(uri)
            return ArrowFSWrapper(fs), root
        except Exception:
            raise ConfigError(f"storage {uri}: no filesystem for it ({e})") from None


def _tmp(rel: str) -> str:
    # Unique: a worker taken for lost may still be writing while its retry writes the same file.
    return f"{rel}.{uuid.uuid4().hex[:8]}.tmp"


class Storage:
    """A sweep's location: ``local`` for a plain path, else files moved through fsspec.
    Paths inside it are relative and '/'-separated, e.g. ``runs/NAME/summary.json``."""

    def __init__(self, location: str | Path) -> None:
        self.location = str(location)
        self.local: Path | None = None if is_uri(location) else Path(location)
        self._fs: Any = None
        self._root = ""

    def __str__(self) -> str:
        return self.location

    @property
    def protocol(self) -> str:
        """"" for a local path, else the URI's scheme."""
        return self.location.split("://", 1)[0] if self.local is None else ""

    def check_shared(self, who: str) -> None:
        """A ``ConfigError`` if ``who`` (worker processes) could not see this storage."""
        if self.protocol in PROCESS_LOCAL:
            raise ConfigError(f"invalid config: storage `{self}` lives in one process, which {who} cannot reach "
                              "(use a path, or a file://, s3:// or gs:// URI)")

    def _resolve(self) -> tuple[Any, str]:
        if self._fs is None:
            self._fs, self._root = _filesystem(self.location)
        return self._fs, self._root

    @property
    def fs(self) -> Any:
        """The fsspec filesystem (URIs only)."""
        return self._resolve()[0]

    def path(self, rel: str) -> str:
        """The filesystem path of ``rel`` (URIs only)."""
        return f"{self._resolve()[1].rstrip('/')}/{rel}"

    def _makedirs(self, rel: str) -> None:
        # Object stores have no directories (a no-op there); local and memory filesystems do.
        self.fs.makedirs(self.path(rel).rsplit("/", 1)[0], exist_ok=True)

    def exists(self, rel: str) -> bool:
        if self.local is not None:
            return (self.local / rel).exists()
        return bool(self.fs.exists(self.path(rel)))

    def finished(self, run: str) -> bool:
        """Whether run ``run`` (a name under runs/) has its summary: trained and tested."""
        if self.local is not None:
            return RunDir(self.local / "runs" / run).is_finished()
        return self.exists(f"runs/{run}/{RunDir.SUMMARY}")

    def run_settings(self, run: str) -> RunSettings:
        """The config.json of run ``run`` (a name under runs/)."""
        if self.local is not None:
            return RunDir(self.local / "runs" / run).settings()
        return RunSettings.parse(self.read_text(f"runs/{run}/{RunDir.CONFIG}"), self.path(f"runs/{run}/{RunDir.CONFIG}"))

    def read_text(self, rel: str) -> str:
        if self.local is not None:
            return (self.local / rel).read_text()
        with self.fs.open(self.path(rel), "r") as fh:
            return fh.read()

    def write_text(self, rel: str, text: str) -> None:
        """Writes a file whole: a reader sees the old one or the new one."""
        if self.local is not None:
            (self.local / rel).parent.mkdir(parents=True, exist_ok=True)
            staged = self.local / (rel + ".tmp")
            staged.write_text(text)
            os.replace(staged, self.local / rel)
            return
        self._makedirs(rel)
        tmp = _tmp(rel)
        with self.fs.open(self.path(tmp), "w") as fh:
            fh.write(text)
        self.fs.mv(self.path(tmp), self.path(rel))

    def put(self, local: Path, rel: str) -> None:
        """Uploads one file, read from one open handle (the copy is of one version even if the
        trainer replaces the file meanwhile) through a temporary name (never half a file)."""
        tmp = _tmp(rel)
        with open(local, "rb") as src:
            self._makedirs(rel)
            with self.fs.open(self.path(tmp), "wb") as dst:
                shutil.copyfileobj(src, dst, 1 << 20)
        self.fs.mv(self.path(tmp), self.path(rel))

    def files(self, rel: str) -> list[str]:
        """Every file under ``rel`` (relative to it), temporaries excluded."""
        base = self.path(rel).rstrip("/")
        if not self.fs.exists(base):
            return []
        found = self.fs.find(base)
        return sorted(p[len(base) + 1:] for p in (str(f).rstrip("/") for f in found)
                      if p.startswith(base + "/") and not p.endswith(".tmp"))

    def get(self, rel: str, local: Path) -> bool:
        """Downloads one file, replacing ``local`` whole; False if the storage has none."""
        try:
            with self.fs.open(self.path(rel), "rb") as src, open(local.with_name(local.name + ".tmp"), "wb") as dst:
                shutil.copyfileobj(src, dst, 1 << 20)
        except FileNotFoundError:
            return False
        os.replace(local.with_name(local.name + ".tmp"), local)
        return True

    def pull(self, rel: str, local: Path) -> int:
        """Downloads the files under ``rel`` into ``local``; returns how many."""
        names = self.files(rel)
        for name in names:
            (local / name).parent.mkdir(parents=True, exist_ok=True)
            self.get(f"{rel}/{name}", local / name)
        return len(names)

    def mirror(self, cache: str | Path | None = None) -> Path:
        """The sweep as a local directory, for ``pead report``: the path itself, or for a URI a
        copy of its sweep.json, study.json (a study's wall times) and runs/ (refreshed) under
        ``cache`` (default ``PEAD_CACHE`` or ~/.cache/pead, then storage/HASH)."""
        if self.local is not None:
            return self.local
        if not self.exists("runs"):
            raise ConfigError(f"{self}: no runs/ there (is it a sweep's storage?)")
        root = Path(cache or Path(os.environ.get("PEAD_CACHE", "~/.cache/pead")).expanduser() / "storage"
                    / hashlib.sha1(self.location.encode()).hexdigest()[:12])
        shutil.rmtree(root / "runs", ignore_errors=True)
        self.pull("runs", root / "runs")
        for name in ("sweep.json", "study.json"):
            if self.exists(name):
                (root / name).write_text(self.read_text(name))
        return root


def _node() -> str:
    ray = sys.modules.get("ray")  # a Ray worker has it loaded; a local worker need not load it
    if ray is not None and ray.is_initialized():
        return "node-" + ray.get_runtime_context().get_node_id()[:12]
    return socket.gethostname()


def scratch_dir(storage: Storage, rel: str) -> Path:
    """Where this node trains a stored run: ``PEAD_SCRATCH`` (default: the temp directory's
    pead-scratch), then the node, the storage and the run."""
    root = Path(os.environ.get("PEAD_SCRATCH") or Path(tempfile.gettempdir()) / "pead-scratch")
    return root / _node() / hashlib.sha1(storage.location.encode()).hexdigest()[:8] / rel


class _Syncer:
    """Pushes a scratch run directory to its storage: every file that changed since the last
    push, the checkpoint after the files it goes with and ``summary.json`` last."""

    def __init__(self, storage: Storage, rel: str, local: Path) -> None:
        self.storage, self.rel, self.local = storage, rel, local
        self._pushed: dict[str, tuple[int, int, int]] = {}
        self._lock = threading.Lock()

    def _stamp(self, name: str) -> tuple[int, int, int] | None:
        try:
            st = (self.local / name).stat()
        except FileNotFoundError:
            return None
        return st.st_ino, st.st_mtime_ns, st.st_size

    def _names(self) -> list[str]:
        return sorted(str(p.relative_to(self.local)) for p in self.local.rglob("*")
                      if p.is_file() and not p.name.endswith(".tmp"))

    def mark(self) -> None:
        """Takes the files there now (just pulled) as pushed."""
        self._pushed = {name: stamp for name in self._names() if (stamp := self._stamp(name)) is not None}

    def _put(self, name: str) -> None:
        stamp = self._stamp(name)
        if stamp is not None and self._pushed.get(name) != stamp:
            try:
                self.storage.put(self.local / name, f"{self.rel}/{name}")
            except FileNotFoundError:  # replaced between the look and the copy: the next push has it
                return
            self._pushed[name] = stamp

    def push(self, only: str = "") -> None:
        """Pushes every changed file (or only the file ``only``)."""
        with self._lock:
            last = (RunDir.CHECKPOINT, RunDir.SUMMARY)
            names = [only] if only else self._names()
            for name in [n for n in names if n not in last] + [n for n in last if n in names]:
                self._put(name)

    def watch(self, stop: threading.Event) -> None:
        """Pushes after every new checkpoint, and progress.csv every ``PROGRESS_S``, until ``stop``."""
        last = time.monotonic()
        while not stop.wait(POLL_S):
            now = self._stamp(RunDir.CHECKPOINT)
            if now is not None and now != self._pushed.get(RunDir.CHECKPOINT):
                self.push()
                last = time.monotonic()
            elif time.monotonic() - last > PROGRESS_S:
                self.push(only=RunDir.PROGRESS)
                last = time.monotonic()


@contextlib.contextmanager
def synced_run(storage: Storage, rel: str) -> Iterator[Path]:
    """The run directory to train in: for a local path the directory itself; for a URI a fresh
    scratch copy of what the storage holds (it, not an older scratch copy, is the truth),
    pushed at every checkpoint and on leaving, failed runs included, then deleted."""
    if storage.local is not None:
        yield storage.local / rel
        return
    local = scratch_dir(storage, rel)
    shutil.rmtree(local, ignore_errors=True)
    local.mkdir(parents=True)
    storage.pull(rel, local)
    syncer, stop = _Syncer(storage, rel, local), threading.Event()
    syncer.mark()
    watcher = threading.Thread(target=syncer.watch, args=(stop,), name=f"pead-sync {rel}", daemon=True)
    watcher.start()
    try:
        yield local
    finally:
        stop.set()
        watcher.join()
        syncer.push()
        shutil.rmtree(local, ignore_errors=True)
