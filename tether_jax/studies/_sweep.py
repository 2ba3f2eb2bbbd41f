"""Batched, sharded, chunked and resumable evaluation of one function over many members.

A *sweep* evaluates a per-member function ``fn(member) -> {name: summary}`` over a batch
of members: any pytree (an Equinox module, a dict ...) whose array leaves all carry a
leading ``member`` axis of the same length. The batch is cut into chunks of
``chunk_size`` members; each chunk is one call of a single compiled, vmapped program
(or one mapping its members ``member_batch`` at a time) whose batch axis is sharded over
every JAX device (a :class:`jax.sharding.Mesh` with one ``"batch"`` axis). The last
chunk is padded by repeating its last member, so all chunks share one shape and the
program is compiled once.

``fn`` must return a mapping of per-member arrays that includes ``"success"`` (a
boolean, e.g. :attr:`tether_jax.ODESolution.success` from a solve with
``throw=False``). Failed members never abort the sweep: they are counted and reported
with their parameters.

With ``out_dir`` every finished chunk is written to ``out_dir/chunks/`` atomically
(temporary file, then :func:`os.replace`), together with a manifest holding a
fingerprint of the sweep (batch values, chunk size, function identity). Running the
same sweep again after an interruption reads the finished chunks back and computes only
the missing ones; the final dataset is identical to that of an uninterrupted run. A
different sweep pointed at the same folder is refused (:class:`SweepMismatchError`).
The final dataset is ``sweep.nc`` (netCDF, default) or ``sweep.zarr`` (a Zarr v3 store,
``format="zarr"``); chunk files are always netCDF, so the format plays no part in
resuming. Only safe formats are read: JSON, netCDF (HDF5) and Zarr v3 (JSON metadata,
numeric arrays; Zarr v2 stores, whose object codecs may unpickle, are refused).

After :func:`jax.distributed.initialize` every process runs the same sweep over the
global devices; each chunk's outputs are gathered to every process, only process 0
writes files and shows the progress bar, and all processes must see one shared
``out_dir``. They check before computing that they hold the same sweep and the same
finished chunks.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import shutil
import sys
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec
from jaxtyping import PyTree

from .._config import require_x64

MEMBER = "member"
"""Name of the batch dimension of every sweep dataset."""

MANIFEST = "sweep.json"
DATASET = "sweep.nc"
DATASETS = {"netcdf": DATASET, "zarr": "sweep.zarr"}
"""File name of the final dataset in ``out_dir`` for each output ``format``."""
CHUNK_DIR = "chunks"
_FORMAT = 1  # bump when the on-disk layout changes: old folders are then refused


class SweepMismatchError(ValueError):
    """``out_dir`` holds chunks of a different sweep; nothing is mixed, nothing is written."""


@dataclasses.dataclass(frozen=True)
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes:
        dataset: :class:`xarray.Dataset` with dimension ``member``; the batch leaves are
            coordinates, the summaries returned by ``fn`` are data variables (``success``
            among them). Attributes: ``fingerprint``, ``n_failed``, ``identity`` (JSON)
            and any ``attrs`` passed in.
        n_failed: members whose ``success`` is ``False``.
        failed: one dict per failed member: ``{"member": index, <parameter>: value, ...}``.
        n_chunks: chunks in the sweep.
        n_resumed: chunks read back from ``out_dir`` instead of computed.
        n_devices: devices the batch axis was sharded over.
        partition: ``"shard_map"`` or ``"gspmd"`` (see :func:`run_sweep`); ``None`` when
            every chunk was resumed.
        compile_s: wall time of tracing + compiling the chunk program [s] (0 if none).
        run_s: wall time spent computing chunks after compilation [s].
        path: the final dataset (``sweep.nc`` file or ``sweep.zarr`` store), or
            ``None`` without ``out_dir``.
    """

    dataset: Any
    n_failed: int
    failed: list[dict[str, Any]]
    n_chunks: int
    n_resumed: int
    n_devices: int
    partition: str | None
    compile_s: float
    run_s: float
    path: Path | None

    @property
    def n_members(self) -> int:
        return int(self.dataset.sizes[MEMBER])

    @property
    def members_per_s(self) -> float:
        """Members computed per second of run time (compilation and resumed chunks excluded)."""
        computed = self.n_members * (self.n_chunks - self.n_resumed) / max(self.n_chunks, 1)
        return computed / self.run_s if self.run_s > 0 else math.nan


# --------------------------------------------------------------------------- helpers


def _leaf_name(path) -> str:
    name = jax.tree_util.keystr(path, simple=True, separator=".")
    return name or "value"


def batch_leaves(batch: PyTree) -> tuple[dict[str, np.ndarray], PyTree, Any, int]:
    """Split ``batch`` into named host arrays, the static part, the treedef and ``n``.

    Raises:
        ValueError: no array leaf, a 0-d leaf, or leading axes of different lengths.
    """
    dynamic, static = eqx.partition(batch, eqx.is_array_like)
    flat, treedef = jax.tree_util.tree_flatten_with_path(dynamic)
    if not flat:
        raise ValueError("`batch` has no array leaves to sweep over.")
    columns: dict[str, np.ndarray] = {}
    n = None
    for path, leaf in flat:
        name = _leaf_name(path)
        arr = np.asarray(leaf)
        if arr.ndim == 0:
            raise ValueError(
                f"`batch` leaf {name!r} is a scalar; every array leaf needs a leading "
                "member axis (build the batch with `stack_members` or `jax.vmap`)."
            )
        if n is None:
            n = arr.shape[0]
        elif arr.shape[0] != n:
            raise ValueError(
                f"`batch` leaf {name!r} has {arr.shape[0]} members along its leading axis, "
                f"others have {n}."
            )
        if name in columns:
            raise ValueError(f"`batch` has two leaves named {name!r}.")
        columns[name] = arr
    assert n is not None
    if n == 0:
        raise ValueError("`batch` has no members (leading axis of length 0).")
    return columns, static, treedef, n


def stack_members(build: Callable[..., PyTree], columns: Mapping[str, Any]) -> PyTree:
    """Build a batch by calling ``build(**scalars)`` once per member, vmapped.

    Every value in ``columns`` is a 1-D array of the same length; ``build`` receives one
    scalar of each and returns one member (e.g. ``TowParams(l1=l1, F=F)``). Leaves that
    do not depend on the columns are broadcast along the member axis.

    Example:
        >>> import jax.numpy as jnp
        >>> build = lambda a, b: {"a": a, "c": jnp.zeros(3)}
        >>> b = stack_members(build, {"a": [1.0, 2.0], "b": [0.0, 0.0]})
        >>> b["c"].shape
        (2, 3)
    """
    cols = {k: jnp.asarray(v) for k, v in columns.items()}
    sizes = {k: v.shape for k, v in cols.items()}
    if any(len(s) != 1 for s in sizes.values()) or len({s[0] for s in sizes.values()}) > 1:
        raise ValueError(f"`columns` must be 1-D arrays of one length, got shapes {sizes}.")
    return eqx.filter_vmap(lambda c: build(**c))(cols)


def default_devices() -> list[jax.Device]:
    """All JAX devices, in a stable order (the global ones after ``jax.distributed``)."""
    return list(jax.devices())


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True, default=str)


def sweep_fingerprint(
    columns: Mapping[str, np.ndarray], chunk_size: int, identity: Any, fn_name: str
) -> str:
    """SHA-256 of everything that fixes a sweep's chunks (not the device count)."""
    leaves = [
        [k, str(v.dtype), list(v.shape), _sha(np.ascontiguousarray(v).tobytes())]
        for k, v in columns.items()
    ]
    doc = {
        "format": _FORMAT,
        "chunk_size": chunk_size,
        "fn": fn_name,
        "identity": identity,
        "leaves": leaves,
    }
    return _sha(_canonical(doc).encode())


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _atomic_write_dataset(ds, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    ds.to_netcdf(tmp, engine="h5netcdf")
    with open(tmp, "rb+") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _fsync_tree(root: Path) -> None:
    for dirpath, _, files in os.walk(root):
        for name in files:
            fd = os.open(os.path.join(dirpath, name), os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        fd = os.open(dirpath, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _atomic_write_zarr(ds, path: Path) -> None:
    """Write a Zarr v3 store to a temporary folder next to ``path``, then rename it.

    A non-empty folder cannot be renamed over another, so an existing store is first
    renamed aside and deleted after the new one is in place: a reader sees the old
    store, nothing, or the new store, never a partial one.
    """
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    ds.to_zarr(tmp, mode="w-", zarr_format=3, consolidated=False)
    _fsync_tree(tmp)
    if path.exists():
        old = path.with_name(f".{path.name}.old-{os.getpid()}")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(path, old)
        os.replace(tmp, path)
        shutil.rmtree(old)
    else:
        os.replace(tmp, path)


def _is_zarr_store(path: Path) -> bool:
    """A Zarr v3 (``zarr.json``) or v2 (``.zgroup``) store; only v3 is read."""
    return path.is_dir() and any((path / m).is_file() for m in ("zarr.json", ".zgroup"))


def _load_dataset(path: Path, remedy: str = "delete it to recompute that chunk"):
    import xarray as xr

    zarr = _is_zarr_store(path)
    if zarr and not (path / "zarr.json").is_file():
        raise SweepMismatchError(
            f"{str(path)!r} is a Zarr v2 store; only Zarr v3 stores are read (the object "
            f"codecs of v2 may unpickle); {remedy}."
        )
    try:
        if zarr:  # zarr_format=3: no pickle codec is registered for it
            return xr.load_dataset(path, engine="zarr", zarr_format=3, consolidated=False)
        return xr.load_dataset(path, engine="h5netcdf")
    except Exception as e:  # unreadable file: tell the user which one
        raise SweepMismatchError(
            f"cannot read sweep file {str(path)!r} ({type(e).__name__}: {e}); {remedy}."
        ) from None


def _dims(name: str, arr: np.ndarray) -> tuple[str, ...]:
    return (MEMBER, *(f"{name}_dim{i}" for i in range(1, arr.ndim)))


def _to_attr(value: Any) -> Any:
    if isinstance(value, bool | np.bool_):
        return int(value)
    if isinstance(value, int | float | str | np.integer | np.floating):
        return value
    return _canonical(value)


def failed_members(dataset) -> list[dict[str, Any]]:
    """Parameters of the members of a sweep dataset whose ``success`` is ``False``."""
    bad = np.flatnonzero(~np.asarray(dataset["success"].values, dtype=bool))
    out = []
    names = [c for c in dataset.coords if c != MEMBER and MEMBER in dataset[c].dims]
    for i in bad:
        row: dict[str, Any] = {MEMBER: int(dataset[MEMBER].values[i])}
        for c in names:
            v = np.asarray(dataset[c].values[i])
            row[c] = v.item() if v.ndim == 0 else v.tolist()
        out.append(row)
    return out


# --------------------------------------------------------------------------- engine


class _ChunkProgram:
    """The compiled, sharded chunk function (members vmapped, or mapped ``member_batch``
    at a time); compiled on first use."""

    def __init__(self, fn, static, treedef, names, padded, devices, partition, member_batch,
                 compiler_options):
        self.fn, self.static, self.treedef, self.names = fn, static, treedef, names
        self.member_batch, self.compiler_options = member_batch, compiler_options
        self.padded, self.n_devices = padded, len(devices)
        self.requested, self.partition = partition, None
        mesh = Mesh(np.asarray(devices, dtype=object), ("batch",))
        self.sharding = NamedSharding(mesh, PartitionSpec("batch"))
        self.compiled = None
        self.compile_s = 0.0

    def _member(self, member):
        out = self.fn(member)
        if not isinstance(out, Mapping) or "success" not in out:
            raise ValueError(
                "the sweep function must return a mapping of per-member summaries that "
                f"includes 'success'; got {type(out).__name__}"
                + (f" with keys {sorted(out)}" if isinstance(out, Mapping) else "")
            )
        res = {}
        for k, v in out.items():
            if not isinstance(k, str):
                raise ValueError(f"summary names must be strings, got {k!r}.")
            v = jnp.asarray(v)  # arrays, so that vmap gives constants a member axis too
            res[k] = v.astype(bool) if k == "success" else v
        return res

    def _call(self, leaves):
        dynamic = jax.tree_util.tree_unflatten(self.treedef, leaves)
        if not self.member_batch:
            return eqx.filter_vmap(self._member)(eqx.combine(dynamic, self.static))
        local = leaves[0].shape[0]  # this device's slice under shard_map
        return jax.lax.map(lambda d: self._member(eqx.combine(d, self.static)), dynamic,
                           batch_size=min(self.member_batch, local))

    def _place(self, host: np.ndarray) -> jax.Array:
        return jax.make_array_from_callback(host.shape, self.sharding, lambda idx: host[idx])

    def _compile(self, leaves, partition: str):
        spec = PartitionSpec("batch")
        fn = self._call
        if partition == "shard_map":
            fn = jax.shard_map(
                fn, mesh=self.sharding.mesh, in_specs=spec, out_specs=spec, check_vma=False
            )
        jitted = jax.jit(fn, in_shardings=self.sharding, out_shardings=self.sharding)
        return jitted.lower(leaves).compile(self.compiler_options)

    def __call__(self, host_leaves: list[np.ndarray]) -> dict[str, np.ndarray]:
        leaves = [self._place(h) for h in host_leaves]
        if self.compiled is None:
            t0 = time.perf_counter()
            mode = self.requested
            if mode == "auto":
                mode = "gspmd" if self.n_devices == 1 else "shard_map"
            if mode == "shard_map" and self.requested == "auto":
                try:
                    self.compiled = self._compile(leaves, "shard_map")
                except Exception as e:  # a library that does not trace under shard_map
                    warnings.warn(
                        f"sweep: the chunk function does not compile under shard_map "
                        f"({type(e).__name__}: {str(e).splitlines()[0][:200]}); falling back "
                        "to a sharded jit, whose batched solver loop synchronises the devices "
                        "at every step.",
                        RuntimeWarning,
                        stacklevel=3,
                    )
                    mode = "gspmd"
            if self.compiled is None:
                self.compiled = self._compile(leaves, mode)
            self.partition = mode
            self.compile_s = time.perf_counter() - t0
        out = self.compiled(leaves)
        if jax.process_count() > 1:  # gather the shards held by other hosts
            from jax.experimental import multihost_utils

            out = multihost_utils.process_allgather(out, tiled=True)
        return {k: np.asarray(v) for k, v in out.items()}


def _pad(arr: np.ndarray, size: int) -> np.ndarray:
    if arr.shape[0] == size:
        return arr
    return np.concatenate([arr, np.repeat(arr[-1:], size - arr.shape[0], axis=0)])


def _check_manifest(out: Path, manifest: dict[str, Any]) -> None:
    path = out / MANIFEST
    chunk_dir = out / CHUNK_DIR
    if path.exists():
        try:
            old = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as e:
            raise SweepMismatchError(f"cannot read {str(path)!r}: {e}") from None
        if not isinstance(old, dict) or old.get("fingerprint") != manifest["fingerprint"]:
            old_fp = old.get("fingerprint") if isinstance(old, dict) else None
            raise SweepMismatchError(
                f"output folder {str(out)!r} holds a different sweep (fingerprint "
                f"{str(old_fp)[:12]}, this one {manifest['fingerprint'][:12]}): the config, "
                "the members or the chunk size changed. Use another output folder or delete "
                "this one; chunks of different sweeps are never mixed."
            )
    elif chunk_dir.exists() and any(chunk_dir.glob("chunk_*.nc")):
        raise SweepMismatchError(
            f"output folder {str(out)!r} holds chunks but no {MANIFEST}; refusing to mix them "
            "with this sweep. Use another output folder or delete this one."
        )


def _agree_across_processes(fingerprint: str, done: list[bool], out: Path | None) -> None:
    """Refuse a multi-process run whose processes hold different sweeps or chunk sets.

    Runs before any chunk is computed: processes that disagreed would place different
    members on their devices, or compute different chunks and wait forever on each other.
    """
    if jax.process_count() == 1:
        return
    from jax.experimental import multihost_utils

    mine = np.frombuffer(bytes.fromhex(fingerprint), dtype=np.uint8)
    fps = np.asarray(multihost_utils.process_allgather(mine))
    for k in range(1, fps.shape[0]):
        if not np.array_equal(fps[k], fps[0]):
            raise SweepMismatchError(
                f"process {k} runs a different sweep (fingerprint {fps[k].tobytes().hex()[:12]}, "
                f"process 0: {fps[0].tobytes().hex()[:12]}); every process must run the same "
                "sweep: same batch, chunk size, function and identity."
            )
    dones = np.asarray(multihost_utils.process_allgather(np.asarray(done, dtype=np.uint8)))
    for k in range(1, dones.shape[0]):
        if not np.array_equal(dones[k], dones[0]):
            raise SweepMismatchError(
                f"processes see different finished chunks in {str(out)!r} (process 0: "
                f"{np.flatnonzero(dones[0]).tolist()}, process {k}: "
                f"{np.flatnonzero(dones[k]).tolist()}); `out_dir` must be one folder shared "
                "by all processes."
            )


def run_sweep(
    fn: Callable[[PyTree], Mapping[str, Any]],
    batch: PyTree,
    *,
    chunk_size: int = 256,
    out_dir: str | os.PathLike | None = None,
    identity: Any = None,
    attrs: Mapping[str, Any] | None = None,
    progress: bool = True,
    devices: Sequence[jax.Device] | None = None,
    partition: str = "auto",
    member_batch: int = 0,
    compiler_options: Mapping[str, Any] | None = None,
    format: str = "netcdf",
) -> SweepResult:
    """Evaluate ``fn`` on every member of ``batch``, chunk by chunk, sharded over devices.

    Args:
        fn: ``member -> {name: array}``: one member in (the batch without its leading
            axis), its summaries out, with a boolean ``"success"`` among them. Traced once,
            vmapped; solve inside it with ``throw=False``.
        batch: pytree whose array leaves all have a leading member axis of one length
            ``n``. Its leaves become coordinates named by their path (``"m1"`` for a
            module field, ``"q0"`` for a dict key, ``"params.l1"`` when nested).
        chunk_size: members per compiled call; bounds memory. Padded up to a multiple of
            the device count inside each chunk (the chunk boundaries do not depend on it).
        out_dir: folder for the chunk files, the manifest and the final dataset;
            ``None`` keeps everything in memory. Rerunning with the same arguments resumes.
            With several processes (:func:`jax.distributed.initialize`) it must be one
            folder shared by all; only process 0 writes.
        identity: JSON-serialisable description of what ``fn`` computes (e.g. the
            config); part of the fingerprint, so that a changed function is refused
            on resume. Stored in the dataset attribute ``identity``.
        attrs: extra dataset attributes (numbers or strings; other values become JSON).
        progress: show a tqdm bar over chunks on stderr (process 0 only).
        devices: devices to shard over; default all (:func:`default_devices`).
        partition: how a chunk is split over several devices. ``"shard_map"``: each
            device runs its own vmapped function on its slice (no communication, so an
            adaptive solver's batched loop runs at each device's own pace);
            ``"gspmd"``: one sharded ``jit`` (the compiler partitions it; the batched
            loop's stopping test is reduced over all devices at every step);
            ``"auto"`` (default): ``"gspmd"`` on one device, else ``"shard_map"``, falling
            back to ``"gspmd"`` with a ``RuntimeWarning`` when the function does not
            compile under ``shard_map`` (as of writing, lineax's solves inside diffrax
            event root-finding do not). Results agree either way (to rounding).
        member_batch: members each device evaluates at once. ``0`` (default): all of its
            slice of the chunk at once (``vmap``); ``k >= 1``: ``jax.lax.map`` over its
            slice, ``k`` members at a time (``vmap`` within each group), so ``1`` solves
            them one by one. A vmapped adaptive solve runs every member until the slowest
            finishes and turns branches into selects over all members; with XLA's CPU
            loops in one kernel (:mod:`tether_jax._config`) one at a time is faster for
            models with events or long fields: the spatial tow's 64-member batch 16.4
            against 2.4 trajectories/s, the N = 40 chain's 100 against 46 orbits/s
            (docs/performance.md); the planar tow's vmapped batch is faster (keep 0).
            Results agree either way (to rounding); not part of the fingerprint.
        compiler_options: XLA options for the chunk program (``None``: XLA's defaults),
            e.g. the spatial tow's :data:`tether_jax.tow.spatial.COMPILER_OPTIONS`;
            not part of the fingerprint.
        format: file format of the final dataset in ``out_dir``: ``"netcdf"`` (default,
            ``sweep.nc``, via h5netcdf) or ``"zarr"`` (``sweep.zarr``, a Zarr v3 store
            written to a temporary folder and renamed into place). Chunk files are netCDF
            either way, so the format is not part of the fingerprint: a sweep may be
            resumed, or finished again, in the other format.

    Returns:
        :class:`SweepResult`.

    Raises:
        ValueError: a malformed batch, ``chunk_size < 1``, ``member_batch < 0``, an unknown
            ``partition`` or ``format``, or ``fn`` not returning a mapping with
            ``"success"``.
        SweepMismatchError: ``out_dir`` belongs to a different sweep, or the processes
            of a multi-process run disagree on the sweep or its finished chunks.

    Example:
        >>> import jax.numpy as jnp
        >>> fn = lambda m: {"y": m["a"] ** 2, "success": m["a"] > 0}
        >>> res = run_sweep(fn, {"a": jnp.array([1.0, 2.0, -1.0])}, chunk_size=2, progress=False)
        >>> res.dataset["y"].values.tolist(), res.n_failed
        ([1.0, 4.0, 1.0], 1)
    """
    import xarray as xr
    from tqdm.auto import tqdm

    require_x64()
    if partition not in ("auto", "shard_map", "gspmd"):
        raise ValueError(f"`partition` must be 'auto', 'shard_map' or 'gspmd', got {partition!r}.")
    if format not in DATASETS:
        raise ValueError(f"`format` must be 'netcdf' or 'zarr', got {format!r}.")
    if (
        not isinstance(chunk_size, int | np.integer)
        or isinstance(chunk_size, bool)
        or chunk_size < 1
    ):
        raise ValueError(f"`chunk_size` must be a positive integer, got {chunk_size!r}.")
    if (
        not isinstance(member_batch, int | np.integer)
        or isinstance(member_batch, bool)
        or member_batch < 0
    ):
        raise ValueError(
            f"`member_batch` must be an integer >= 0 (0: vmap), got {member_batch!r}."
        )
    columns, static, treedef, n = batch_leaves(batch)
    names = list(columns)
    if MEMBER in names:
        raise ValueError(f"`batch` may not have a leaf named {MEMBER!r}.")
    devices = list(devices) if devices is not None else default_devices()
    if not devices:
        raise ValueError("`devices` is empty.")
    chunk = min(int(chunk_size), n)
    n_chunks = -(-n // chunk)
    padded = -(-chunk // len(devices)) * len(devices)
    fn_name = f"{getattr(fn, '__module__', '')}.{getattr(fn, '__qualname__', type(fn).__name__)}"
    fingerprint = sweep_fingerprint(columns, chunk, identity, fn_name)
    writer = jax.process_index() == 0

    out = Path(out_dir) if out_dir is not None else None
    chunk_dir = out / CHUNK_DIR if out is not None else None
    if out is not None:
        manifest = {
            "format": _FORMAT,
            "fingerprint": fingerprint,
            "n_members": n,
            "chunk_size": chunk,
            "n_chunks": n_chunks,
            "identity": identity,
        }
        _check_manifest(out, manifest)
        if writer:
            chunk_dir.mkdir(parents=True, exist_ok=True)
            for stale in chunk_dir.glob(".chunk_*.tmp-*"):
                stale.unlink(missing_ok=True)
            for stale in (*out.glob(".sweep.*.tmp-*"), *out.glob(".sweep.zarr.old-*")):
                if stale.is_dir():
                    shutil.rmtree(stale)
                else:
                    stale.unlink(missing_ok=True)
            if not (out / MANIFEST).exists():
                _atomic_write_bytes(
                    out / MANIFEST, (json.dumps(manifest, indent=1) + "\n").encode()
                )

    program = _ChunkProgram(fn, static, treedef, names, padded, devices, partition,
                            int(member_batch), None if compiler_options is None
                            else dict(compiler_options))
    results: list[dict[str, np.ndarray] | None] = [None] * n_chunks
    n_resumed = 0
    if chunk_dir is not None:
        for i in range(n_chunks):
            path = chunk_dir / f"chunk_{i:05d}.nc"
            if path.exists():
                ds = _load_dataset(path)
                start, stop = i * chunk, min((i + 1) * chunk, n)
                if (
                    ds.attrs.get("fingerprint") != fingerprint
                    or int(ds.attrs.get("start", -1)) != start
                    or int(ds.attrs.get("stop", -1)) != stop
                ):
                    raise SweepMismatchError(
                        f"chunk file {str(path)!r} does not belong to this sweep (its "
                        "fingerprint or member range differs); delete the folder or use another."
                    )
                results[i] = {k: ds[k].values for k in ds.data_vars}
                n_resumed += 1
    _agree_across_processes(fingerprint, [r is not None for r in results], out)

    run_s = 0.0
    bar = tqdm(
        total=n_chunks,
        initial=n_resumed,
        unit="chunk",
        desc="sweep",
        disable=not (progress and writer),
        file=sys.stderr,
        dynamic_ncols=True,
    )
    n_failed = sum(int((~r["success"].astype(bool)).sum()) for r in results if r is not None)
    bar.set_postfix(failed=n_failed)
    keys: list[str] | None = next((list(r) for r in results if r is not None), None)
    try:
        for i in range(n_chunks):
            if results[i] is not None:
                continue
            start, stop = i * chunk, min((i + 1) * chunk, n)
            host = [_pad(columns[k][start:stop], padded) for k in names]
            first = program.compiled is None
            t0 = time.perf_counter()
            res = {k: v[: stop - start] for k, v in program(host).items()}
            dt = time.perf_counter() - t0
            run_s += dt - (program.compile_s if first else 0.0)
            if keys is not None and sorted(keys) != sorted(res):
                raise SweepMismatchError(
                    f"chunk {i} has summaries {sorted(res)}, the resumed chunks {sorted(keys)}; "
                    "the sweep function changed without a change of `identity`."
                )
            keys = list(res)
            clash = sorted(set(keys) & {*names, MEMBER})
            if clash:
                raise ValueError(f"summary names {clash} clash with batch leaf names.")
            results[i] = res
            n_failed += int((~res["success"]).sum())
            if chunk_dir is not None and writer:
                ds = xr.Dataset(
                    {k: (_dims(k, v), v) for k, v in res.items()},
                    coords={MEMBER: np.arange(start, stop)},
                    attrs={"fingerprint": fingerprint, "chunk": i, "start": start, "stop": stop},
                )
                _atomic_write_dataset(ds, chunk_dir / f"chunk_{i:05d}.nc")
            bar.update(1)
            bar.set_postfix(failed=n_failed)
    finally:
        bar.close()

    assert keys is not None
    data = {k: np.concatenate([r[k] for r in results]) for k in keys}
    data["success"] = data["success"].astype(bool)
    coords = {MEMBER: np.arange(n)}
    coords.update({k: (_dims(k, v), v) for k, v in columns.items()})
    n_failed = int((~data["success"]).sum())
    ds_attrs = {"fingerprint": fingerprint, "n_failed": n_failed, "identity": _canonical(identity)}
    ds_attrs.update({k: _to_attr(v) for k, v in (attrs or {}).items()})
    dataset = xr.Dataset(
        {k: (_dims(k, v), v) for k, v in data.items()}, coords=coords, attrs=ds_attrs
    )
    path = None
    if out is not None:
        path = out / DATASETS[format]
        if writer:
            if format == "zarr":
                _atomic_write_zarr(dataset, path)
            else:
                _atomic_write_dataset(dataset, path)
        if jax.process_count() > 1:  # return only once the dataset is on disk
            from jax.experimental import multihost_utils

            multihost_utils.sync_global_devices(f"tether_jax sweep {fingerprint} written")
    return SweepResult(
        dataset=dataset,
        n_failed=n_failed,
        failed=failed_members(dataset),
        n_chunks=n_chunks,
        n_resumed=n_resumed,
        n_devices=len(devices),
        partition=program.partition,
        compile_s=program.compile_s,
        run_s=run_s,
        path=path,
    )


def load_sweep(path: str | os.PathLike):
    """Read a sweep dataset written by :func:`run_sweep`.

    Args:
        path: a ``sweep.nc`` file, a ``sweep.zarr`` store, or the sweep's ``out_dir``
            holding exactly one of them.

    Returns:
        :class:`xarray.Dataset`, loaded into memory.

    Raises:
        FileNotFoundError: no dataset at ``path``.
        ValueError: ``path`` is a folder holding both ``sweep.nc`` and ``sweep.zarr``.
        SweepMismatchError: the file cannot be read.
    """
    p = Path(path)
    if p.is_dir() and not _is_zarr_store(p):
        found = [p / name for name in DATASETS.values() if (p / name).exists()]
        if not found:
            raise FileNotFoundError(
                f"no sweep dataset in {str(p)!r} (looked for {', '.join(DATASETS.values())})."
            )
        if len(found) > 1:
            raise ValueError(
                f"{str(p)!r} holds both {' and '.join(f.name for f in found)}; pass the one "
                "to read."
            )
        p = found[0]
    elif not p.exists():
        raise FileNotFoundError(f"no sweep dataset at {str(p)!r}.")
    return _load_dataset(p, remedy="rerun the sweep to rewrite it")


def unstack_members(dataset, names: Sequence[str] | None = None):
    """A grid sweep's dataset with ``member`` replaced by one dimension per grid axis.

    Args:
        dataset: from :func:`run_sweep` / :func:`load_sweep`.
        names: the grid coordinates; default the dataset attribute ``grid_axes``
            (written by :func:`tether_jax.studies.run_config` for a ``[grid]``).

    Returns:
        :class:`xarray.Dataset` with dimensions ``names`` (in that order) instead of
        ``member``.
    """
    if names is None:
        raw = dataset.attrs.get("grid_axes")
        if raw is None:
            raise ValueError("`names` not given and the dataset has no `grid_axes` attribute.")
        names = json.loads(raw) if isinstance(raw, str) else list(np.atleast_1d(raw))
    names = [str(n) for n in names]
    ds = dataset.reset_coords([c for c in dataset.coords if c not in (MEMBER, *names)])
    ds = ds.drop_vars(MEMBER).set_index({MEMBER: names}).unstack(MEMBER)
    return ds.transpose(*names, ...)
