"""Labeled datasets of motions: shards of (q1, q2, sv) plus a manifest.

A dataset is a folder::

    manifest.json          how the data were made, and every completed shard
    shard-00000.npz        q1 (n, dof), q2 (n, dof), sv (n,) m³, cells (n,), local (n,) bool
    shard-00001.npz        ...

Pairs follow the paper: c1 and c2 independent and uniform within the robot's bounds. With
``local_fraction = F`` a share F of each shard's rows are *short* motions instead: c1
uniform, and c2 = clip(c1 + δ, lower, upper) with δ_i uniform in
``[-s, s] · (upper_i - lower_i)`` for ``s = local_scale`` (default 0.1). Planners ask the
metric about neighbours, so short motions are what matter most.

Every shard is a pure function of (seed, shard index, shard size, local settings): the
same command gives the same rows whatever the number of workers, and a run that was killed
resumes where it stopped. Shards are written to a temporary file and renamed into place,
then recorded in the manifest, itself replaced atomically; a shard not in the manifest is
labeled again (to the same rows), so no row is ever lost or duplicated.

Two backends label the shards: local processes (``workers``), or tasks on a
``dask.distributed`` cluster (``scheduler``, see :mod:`._dask`). Either way the process
that called :func:`build_dataset` writes every shard and the manifest, so the folder is the
same whichever backend made it, and a run started on one backend resumes on the other.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import threading
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .._warn import warn
from ..errors import SVPlanningError
from ..robots import Robot, RobotSpec, load_robot, robot_spec
from ..sweep import LABELER_VERSION, Decomposition, SweptVolumeLabeler

if TYPE_CHECKING:
    from distributed import Client

MANIFEST = "manifest.json"
FORMAT = "sv-planning-dataset/1"


class DatasetError(SVPlanningError):
    """A dataset folder that is missing, corrupt, incomplete, or made with other settings.

    Also a labeling run that cannot go on: a Dask scheduler that cannot be reached, or a
    shard whose task failed on every attempt (the shards completed so far are kept).
    """


@dataclass(frozen=True)
class DatasetSpec:
    """How a dataset is made; every field is recorded in its manifest.

    Attributes:
        robot: the robot, a :class:`~sv_planning.robots.RobotSpec`; a built-in robot name
            or a URDF path (a string), or a spec's ``to_dict()`` data, are taken as their
            spec. :func:`build_dataset` records the spec with its content hash, and every
            worker rebuilds the robot from it (and refuses files that hash otherwise).
        pairs: number of labeled motions.
        seed: the random seed; shard k draws from ``default_rng([seed, k])``.
        resolution: Δ of the labeler, metres.
        steps: N of the labeler.
        local_fraction: share of short motions in each shard, in [0, 1].
        local_scale: half-width of a short motion's step, as a fraction of each range.
        shard_size: rows per shard (the last shard may be shorter).
        group_size: rows per query: each group of this many consecutive rows shares its
            c1 (a query with its candidates, for neighbour-ranking metrics); 1 for
            independent pairs.
        decompose: the labeler's ``decompose``: None (meshes as their convex hulls), or a
            :class:`~sv_planning.sweep.Decomposition` (True or its dict are taken as
            one) splitting non-convex meshes into convex parts. Recorded as its settings,
            so a folder labeled with other settings, or without, is refused; a manifest
            from before this field reads as None.
    """

    robot: RobotSpec
    pairs: int
    seed: int = 0
    resolution: float = 0.025
    steps: int = 100
    local_fraction: float = 0.0
    local_scale: float = 0.1
    shard_size: int = 1000
    group_size: int = 1
    decompose: Decomposition | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "robot", robot_spec(self.robot))
        object.__setattr__(self, "decompose", Decomposition.of(self.decompose))
        if not isinstance(self.pairs, (int, np.integer)) or self.pairs < 1:
            raise DatasetError(f"pairs must be a positive integer, got {self.pairs!r}")
        if not isinstance(self.shard_size, (int, np.integer)) or self.shard_size < 1:
            raise DatasetError(f"shard_size must be a positive integer, got {self.shard_size!r}")
        if not 0.0 <= self.local_fraction <= 1.0:
            raise DatasetError(f"local_fraction must be in [0, 1], got {self.local_fraction}")
        if not isinstance(self.group_size, (int, np.integer)) or self.group_size < 1:
            raise DatasetError(f"group_size must be a positive integer, got {self.group_size!r}")
        if self.shard_size % self.group_size or self.pairs % self.group_size:
            raise DatasetError(
                f"pairs ({self.pairs}) and shard_size ({self.shard_size}) must be multiples "
                f"of group_size ({self.group_size})"
            )
        if not 0.0 < self.local_scale <= 1.0:
            raise DatasetError(f"local_scale must be in (0, 1], got {self.local_scale}")

    def to_dict(self) -> dict:
        """The spec as plain JSON data (the manifest's ``spec``); ``DatasetSpec(**d)`` reads it."""
        out = asdict(self)
        out["robot"] = self.robot.to_dict()
        return out

    @property
    def shards(self) -> int:
        """Number of shards."""
        return -(-self.pairs // self.shard_size)

    def shard_rows(self, k: int) -> int:
        """Rows of shard ``k``."""
        return min(self.shard_size, self.pairs - k * self.shard_size)


def sample_pairs(
    robot: Robot,
    n: int,
    rng: np.random.Generator,
    local_fraction: float = 0.0,
    local_scale: float = 0.1,
    group_size: int = 1,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Draw ``n`` motions: uniform pairs, and a share ``local_fraction`` of short ones.

    With ``group_size`` g > 1, each run of g rows shares one uniformly drawn c1.

    Returns:
        (q1, q2, local): configurations (n, dof) and a boolean mask of the short motions.
    """
    q1 = np.repeat(robot.sample_uniform(n // group_size, rng), group_size, axis=0)
    far = robot.sample_uniform(n, rng)
    span = robot.upper - robot.lower
    step = rng.uniform(-local_scale, local_scale, size=(n, robot.dof)) * span
    near = np.clip(q1 + step, robot.lower, robot.upper)
    local = np.zeros(n, dtype=bool)
    local[: int(round(local_fraction * n))] = True
    local = rng.permutation(local)
    q2 = np.where(local[:, None], near, far)
    return q1, q2, local


def _checksum(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(tmp)
    try:
        write(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _write_json(path: Path, obj: dict) -> None:
    _atomic_write(path, lambda p: p.write_text(json.dumps(obj, indent=1) + "\n"))


def shard_name(k: int) -> str:
    """File name of shard ``k``."""
    return f"shard-{k:05d}.npz"


# ---- labeling, in worker processes -----------------------------------------------------------

_WORKER: dict = {}


def _worker_init(robot: RobotSpec, resolution: float, steps: int, decompose=None) -> None:
    robot = load_robot(robot)
    _WORKER["labeler"] = SweptVolumeLabeler(
        robot, resolution=resolution, steps=steps, decompose=decompose
    )


def label_shard(spec: DatasetSpec, k: int, labeler: SweptVolumeLabeler | None = None) -> dict:
    """Label shard ``k`` of ``spec``: a pure function of the spec and k."""
    labeler = labeler or _WORKER["labeler"]
    rng = np.random.default_rng([spec.seed, k])
    q1, q2, local = sample_pairs(
        labeler.robot,
        spec.shard_rows(k),
        rng,
        spec.local_fraction,
        spec.local_scale,
        spec.group_size,
    )
    cells = labeler.counts(q1, q2)
    return {
        "q1": q1,
        "q2": q2,
        "sv": cells * labeler.cell_volume,
        "cells": cells,
        "local": local,
    }


_THREAD = threading.local()


def _labeler_for(spec: DatasetSpec) -> SweptVolumeLabeler:
    """This thread's labeler for ``spec``'s robot and grid, made once and reused."""
    key = (spec.robot, spec.resolution, spec.steps, spec.decompose)
    if getattr(_THREAD, "key", None) != key:
        _THREAD.labeler = SweptVolumeLabeler(
            load_robot(spec.robot),
            resolution=spec.resolution,
            steps=spec.steps,
            decompose=spec.decompose,
        )
        _THREAD.key = key
    return _THREAD.labeler


def label_task(spec: DatasetSpec, k: int, labeler_version: str) -> dict:
    """On a Dask worker: the arrays of shard ``k``, from this worker thread's cached labeler.

    Raises:
        DatasetError: the worker's labeler version is not the client's ``labeler_version``.
    """
    if labeler_version != LABELER_VERSION:
        raise DatasetError(
            f"this worker's sv-planning has labeler version {LABELER_VERSION!r}, the client's "
            f"{labeler_version!r}: install the same sv-planning on the client and every worker"
        )
    # looked up on the module at call time, so a test can stand in for label_shard
    return label_shard(spec, k, _labeler_for(spec))


def _label_shard_job(args):
    spec, k = args
    return k, label_shard(spec, k)


# ---- the dataset folder ----------------------------------------------------------------------


def _robot_record(robot: Robot) -> dict:
    spec = robot.spec
    record = {
        "ref": spec.name if spec.is_builtin else spec.urdf or spec.mesh,
        "name": robot.name,
        "dof": robot.dof,
        "joint_names": list(robot.joint_names),
        "lower": robot.lower.tolist(),
        "upper": robot.upper.tolist(),
        "spec": spec.to_dict(),
        "sha256": spec.sha256,
    }
    if spec.urdf is not None:
        record["urdf_sha256"] = _checksum(Path(spec.urdf))
    return record


def _read_manifest(out: Path) -> dict | None:
    path = out / MANIFEST
    if not path.exists():
        return None
    try:
        manifest = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise DatasetError(f"{path} is not a readable manifest: {exc}") from exc
    if manifest.get("format") != FORMAT:
        raise DatasetError(f"{path} has format {manifest.get('format')!r}, expected {FORMAT!r}")
    return manifest


def build_dataset(
    spec: DatasetSpec,
    out: str | os.PathLike,
    workers: int | None = None,
    progress: bool = True,
    scheduler: str | Client | None = None,
    scheduler_timeout: float = 5.0,
    device: str | None = None,
) -> dict:
    """Label ``spec`` into the folder ``out``, resuming whatever an earlier run completed.

    Args:
        spec: what to label.
        out: the dataset folder (created if needed).
        workers: processes to label with (default: all CPUs); 1 labels in this process.
            Not with ``scheduler``: there the cluster's workers label.
        progress: show a progress bar with rate and time left.
        scheduler: label on a ``dask.distributed`` cluster instead of local processes: the
            scheduler's address (``"tcp://host:8786"``) or a connected
            ``distributed.Client``. Needs the ``sv-planning[dask]`` extra here and
            sv-planning on the workers. Each shard is one task that returns its rows;
            this process writes the shards and the manifest, so the workers need no
            shared filesystem.
        scheduler_timeout: seconds to wait for the scheduler to answer.
        device: label with the labeler's torch backend on this device (``"cuda"``,
            ``"cpu"``), in this process, a shard per batch; the labels are the C kernel's,
            bit for bit, so a dataset may be resumed with another device. Not with
            ``scheduler`` or ``workers``.

    Returns:
        The manifest.

    Raises:
        DatasetError: ``out`` holds a dataset made with other settings, or is unwritable;
            ``scheduler`` is given but Dask is not installed, the scheduler cannot be
            reached, or a shard failed on the cluster on every attempt; ``device`` with
            ``scheduler`` or ``workers``.
        LabelerSettingsError: a ``device`` that cannot be used.
    """
    if scheduler is not None and workers is not None:
        raise DatasetError(
            f"workers={workers!r} sets local processes; with scheduler={scheduler!r} the "
            "cluster's workers label: pass one of the two"
        )
    if device is not None:
        if scheduler is not None or workers not in (None, 1):
            raise DatasetError(
                f"device={device!r} labels in this process; it does not combine with "
                f"workers={workers!r} or scheduler={scheduler!r}"
            )
        from ..sweep.labeler import check_device

        check_device(device)  # a bad device fails before any folder is made
    if scheduler is None:
        return _build(spec, out, workers, progress, None, device)
    from .._dask import connect

    with connect(scheduler, scheduler_timeout, "labeling", DatasetError) as client:
        return _build(spec, out, workers, progress, client)


def _build(spec, out, workers, progress, client, device=None) -> dict:
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DatasetError(f"cannot create dataset folder {out}: {exc}") from exc
    if not os.access(out, os.W_OK):
        raise DatasetError(f"dataset folder {out} is not writable")
    robot = load_robot(spec.robot)
    # the spec with the content hash of the robot's files: workers refuse other files
    spec = replace(spec, robot=robot.spec)
    settings = spec.to_dict()
    manifest = _read_manifest(out)
    if manifest is None:
        manifest = {
            "format": FORMAT,
            "spec": settings,
            "robot": _robot_record(robot),
            "labeler_version": LABELER_VERSION,
            "local_distribution": (
                "c2 = clip(c1 + d, lower, upper), d_i ~ U(-s, s) * (upper_i - lower_i), "
                "s = local_scale; other rows: c1, c2 ~ U(lower, upper)"
            ),
            "shards": {},
            "complete": False,
        }
    else:
        _check_same_spec(manifest, settings, out)
    lock = _lock(out)
    try:
        return _build_locked(spec, out, robot, manifest, workers, progress, client, device)
    finally:
        lock.close()


def _lock(out: Path):
    """Hold an exclusive lock on ``out`` for this run: two runs must not interleave."""
    import fcntl

    handle = open(out / ".lock", "w")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        handle.close()
        raise DatasetError(f"another run is labeling into {out}; wait for it to finish") from exc
    return handle


def _build_locked(spec, out, robot, manifest, workers, progress, client, device=None) -> dict:
    for stale in out.glob(".*.tmp"):  # debris of an interrupted write
        stale.unlink(missing_ok=True)

    done = manifest["shards"]
    for name in list(done):  # a recorded shard that is gone or changed is labeled again
        file = out / name
        if not file.is_file() or _checksum(file) != done[name]["sha256"]:
            warn(f"{file} is missing or does not match its checksum; labeling it again")
            del done[name]
    todo = [k for k in range(spec.shards) if shard_name(k) not in done]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(
            total=spec.pairs,
            initial=sum(s["rows"] for s in done.values()),
            unit="pair",
            desc=f"label {robot.name}",
            smoothing=0.05,
        )

    def record(k: int, arrays: dict) -> None:
        path = out / shard_name(k)
        _atomic_write(path, lambda p: _save_npz(p, arrays))
        done[shard_name(k)] = {"rows": int(len(arrays["sv"])), "sha256": _checksum(path)}
        manifest["rows"] = sum(s["rows"] for s in done.values())
        manifest["complete"] = len(done) == spec.shards
        _write_json(out / MANIFEST, manifest)
        if bar is not None:
            bar.update(len(arrays["sv"]))

    _write_json(out / MANIFEST, manifest)
    shards = None
    try:
        if client is not None:
            from ._dask import label_on_cluster

            shards = label_on_cluster(client, spec, todo, label_task, shard_name, DatasetError)
        else:
            shards = _label_locally(spec, robot, todo, workers, device)
        for k, arrays in shards:
            record(k, arrays)
    finally:
        if shards is not None:
            shards.close()  # stop the pool or cancel the cluster's tasks now, not at GC
        if bar is not None:
            bar.close()
    return manifest


def _label_locally(
    spec: DatasetSpec, robot: Robot, todo: list[int], workers: int | None, device=None
):
    """Yield ``(k, arrays)`` for the shards ``todo``, labeled in local processes."""
    workers = workers or os.cpu_count() or 1
    if device is not None or workers == 1 or len(todo) <= 1:
        labeler = SweptVolumeLabeler(
            robot,
            resolution=spec.resolution,
            steps=spec.steps,
            device=device,
            decompose=spec.decompose,
        )
        for k in todo:
            yield k, label_shard(spec, k, labeler)
    else:
        import multiprocessing as mp

        if spec.decompose is not None:  # decompose once here: the workers read the cache
            SweptVolumeLabeler(
                robot, resolution=spec.resolution, steps=spec.steps, decompose=spec.decompose
            )
        ctx = mp.get_context("spawn")
        with ctx.Pool(
            min(workers, len(todo)),
            initializer=_worker_init,
            initargs=(spec.robot, spec.resolution, spec.steps, spec.decompose),
        ) as pool:
            yield from pool.imap_unordered(_label_shard_job, [(spec, k) for k in todo])


def _save_npz(path: Path, arrays: dict) -> None:
    with open(path, "wb") as f:
        np.savez(f, **arrays)


def _check_same_spec(manifest: dict, settings: dict, out: Path) -> None:
    if manifest.get("labeler_version") != LABELER_VERSION:
        raise DatasetError(
            f"{out} was labeled by labeler version {manifest.get('labeler_version')!r}, "
            f"this is version {LABELER_VERSION!r}; label into a new folder"
        )
    defaults = {f.name: f.default for f in fields(DatasetSpec)}
    old = {**defaults, **manifest.get("spec", {})}
    try:
        old_robot = robot_spec(old["robot"])
    except SVPlanningError as exc:
        raise DatasetError(f"{out}/{MANIFEST} describes its robot unreadably: {exc}") from exc
    new_robot = robot_spec(settings["robot"])
    if old_robot.sha256 is None:  # a manifest from before robots were hashed: its name
        new_robot = new_robot.without_hash()
    elif old_robot.without_hash() == new_robot.without_hash() and old_robot != new_robot:
        raise DatasetError(
            f"{out} was labeled for {old_robot} whose files hashed to "
            f"{old_robot.sha256[:12]}...; they hash to {new_robot.sha256[:12]}... now: the URDF, "
            "SRDF or a mesh changed since; label into a new folder"
        )
    old["robot"], settings = old_robot.to_dict(), {**settings, "robot": new_robot.to_dict()}
    diff = {k: (old.get(k), v) for k, v in settings.items() if old.get(k) != v}
    if diff:
        parts = ", ".join(f"{k}: {a!r} there, {b!r} asked" for k, (a, b) in diff.items())
        raise DatasetError(f"{out} holds a dataset made with other settings ({parts})")


@dataclass
class Dataset:
    """The rows of a complete dataset, concatenated in shard order."""

    q1: np.ndarray
    q2: np.ndarray
    sv: np.ndarray
    local: np.ndarray
    manifest: dict = field(repr=False)

    def __len__(self) -> int:
        return len(self.sv)

    @property
    def spec(self) -> DatasetSpec:
        """How the dataset was made (its robot with the content hash, where recorded)."""
        return DatasetSpec(**self.manifest["spec"])

    @property
    def robot_spec(self) -> RobotSpec:
        """The robot the motions are of; :func:`~sv_planning.robots.load_robot` rebuilds it."""
        return self.spec.robot

    @property
    def digest(self) -> str:
        """A hash of the manifest's shard checksums: names this exact data."""
        shards = self.manifest["shards"]
        text = "\n".join(f"{k}:{shards[k]['sha256']}" for k in sorted(shards))
        return hashlib.sha256(text.encode()).hexdigest()


def load_dataset(path: str | os.PathLike, verify: bool = True) -> Dataset:
    """Load a complete dataset, checking every shard against its recorded checksum.

    Raises:
        DatasetError: no manifest, an incomplete run, a missing or corrupt shard.
    """
    path = Path(path)
    manifest = _read_manifest(path)
    if manifest is None:
        raise DatasetError(f"{path} has no {MANIFEST}: not a dataset folder")
    spec = DatasetSpec(**manifest["spec"])
    if not manifest.get("complete"):
        have = sum(s["rows"] for s in manifest["shards"].values())
        raise DatasetError(
            f"{path} is incomplete ({have} of {spec.pairs} rows); rerun the same "
            "`sv-planning label` command to finish it"
        )
    parts = {name: [] for name in ("q1", "q2", "sv", "local")}
    for k in range(spec.shards):
        name = shard_name(k)
        entry = manifest["shards"].get(name)
        file = path / name
        if entry is None or not file.is_file():
            raise DatasetError(f"{path} is missing shard {name}")
        if verify and _checksum(file) != entry["sha256"]:
            raise DatasetError(f"shard {file} does not match its checksum: corrupt or changed")
        try:
            with np.load(file, allow_pickle=False) as z:
                for key in parts:
                    parts[key].append(z[key])
        except (OSError, ValueError, KeyError) as exc:
            raise DatasetError(f"cannot read shard {file}: {exc}") from exc
    return Dataset(
        **{k: np.concatenate(v) for k, v in parts.items()},
        manifest=manifest,
    )
