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
import math
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import jax
import numpy as np
from jaxtyping import PyTree

from .._config import require_x64
from ._batch import MEMBER, batch_leaves, failed_members
from ._program import ChunkProgram, default_devices
from ._store import (
    DATASETS,
    SweepMismatchError,
    SweepStore,
    assemble_dataset,
    sweep_fingerprint,
)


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
            models with events or long fields (the spatial tow, the deployed chain); the
            planar tow's vmapped batch is faster (keep 0) (docs/performance.md, section
            "Sweeps").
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
    require_x64()
    _check_arguments(chunk_size, member_batch, partition, format)
    plan = _plan_chunks(fn, batch, chunk_size, identity, devices)
    out = Path(out_dir) if out_dir is not None else None
    store = _open_store(out, plan, identity)
    program = ChunkProgram(
        fn,
        plan.static,
        plan.treedef,
        plan.padded,
        plan.devices,
        partition,
        member_batch,
        compiler_options,
    )
    results = store.resume(plan.bounds) if store is not None else [None] * plan.n_chunks
    n_resumed = sum(r is not None for r in results)
    _agree_across_processes(plan.fingerprint, [r is not None for r in results], out)
    run_s, keys = _compute_chunks(program, plan, results, store, progress)
    dataset = assemble_dataset(plan.columns, results, keys, plan.fingerprint, identity, attrs)
    path = store.write_dataset(dataset, format) if store is not None else None
    return SweepResult(
        dataset=dataset,
        n_failed=dataset.attrs["n_failed"],
        failed=failed_members(dataset),
        n_chunks=plan.n_chunks,
        n_resumed=n_resumed,
        n_devices=len(plan.devices),
        partition=program.partition,
        compile_s=program.compile_s,
        run_s=run_s,
        path=path,
    )


# --------------------------------------------------------------------------- phases


def _is_integer_at_least(value: Any, minimum: int) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool) and value >= minimum


def _check_arguments(chunk_size: Any, member_batch: Any, partition: Any, format: Any) -> None:
    """Refuse an unknown ``partition`` or ``format``, or a ``chunk_size`` or
    ``member_batch`` that is not an integer in range (``ValueError``)."""
    if partition not in ("auto", "shard_map", "gspmd"):
        raise ValueError(f"`partition` must be 'auto', 'shard_map' or 'gspmd', got {partition!r}.")
    if format not in DATASETS:
        raise ValueError(f"`format` must be 'netcdf' or 'zarr', got {format!r}.")
    if not _is_integer_at_least(chunk_size, 1):
        raise ValueError(f"`chunk_size` must be a positive integer, got {chunk_size!r}.")
    if not _is_integer_at_least(member_batch, 0):
        raise ValueError(f"`member_batch` must be an integer >= 0 (0: vmap), got {member_batch!r}.")


@dataclasses.dataclass(frozen=True)
class _Plan:
    """How a sweep's members are cut into chunks and laid out on the devices.

    Attributes:
        columns: the batch's array leaves by name, as host arrays of ``n`` members.
        static: the batch's non-array part.
        treedef: tree structure of the array leaves (in ``columns`` order).
        n: members in the sweep.
        devices: devices the batch axis is sharded over.
        chunk: members per chunk (``chunk_size``, at most ``n``).
        n_chunks: chunks in the sweep.
        padded: members per compiled call: ``chunk`` rounded up to a multiple of the
            device count.
        fingerprint: :func:`sweep_fingerprint` of the sweep.
        writer: whether this process writes files and shows progress (process 0).
    """

    columns: dict[str, np.ndarray]
    static: PyTree
    treedef: Any
    n: int
    devices: list[jax.Device]
    chunk: int
    n_chunks: int
    padded: int
    fingerprint: str
    writer: bool

    @property
    def bounds(self) -> list[tuple[int, int]]:
        """``(start, stop)`` of the members of each chunk."""
        return [(i * self.chunk, min((i + 1) * self.chunk, self.n)) for i in range(self.n_chunks)]


def _plan_chunks(
    fn: Callable,
    batch: PyTree,
    chunk_size: int,
    identity: Any,
    devices: Sequence[jax.Device] | None,
) -> _Plan:
    """Split the batch into named leaves, cut it into chunks and fingerprint the sweep.

    Raises:
        ValueError: a malformed batch, a leaf named ``member``, or no devices.
    """
    columns, static, treedef, n = batch_leaves(batch)
    if MEMBER in columns:
        raise ValueError(f"`batch` may not have a leaf named {MEMBER!r}.")
    devices = list(devices) if devices is not None else default_devices()
    if not devices:
        raise ValueError("`devices` is empty.")
    chunk = min(int(chunk_size), n)
    fn_name = f"{getattr(fn, '__module__', '')}.{getattr(fn, '__qualname__', type(fn).__name__)}"
    return _Plan(
        columns=columns,
        static=static,
        treedef=treedef,
        n=n,
        devices=devices,
        chunk=chunk,
        n_chunks=-(-n // chunk),
        padded=-(-chunk // len(devices)) * len(devices),
        fingerprint=sweep_fingerprint(columns, chunk, identity, fn_name),
        writer=jax.process_index() == 0,
    )


def _open_store(out: Path | None, plan: _Plan, identity: Any) -> SweepStore | None:
    """The output folder, checked against this sweep and prepared (``None``: in memory)."""
    if out is None:
        return None
    return SweepStore.open(
        out,
        fingerprint=plan.fingerprint,
        n_members=plan.n,
        chunk_size=plan.chunk,
        n_chunks=plan.n_chunks,
        identity=identity,
        writer=plan.writer,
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


def _check_summaries(
    i: int, res: Mapping[str, Any], keys: list[str] | None, names: list[str]
) -> None:
    """Refuse chunk ``i``'s summaries when their names differ from those of the chunks
    before it (``SweepMismatchError``) or clash with the batch leaves (``ValueError``)."""
    if keys is not None and sorted(keys) != sorted(res):
        raise SweepMismatchError(
            f"chunk {i} has summaries {sorted(res)}, the resumed chunks {sorted(keys)}; "
            "the sweep function changed without a change of `identity`."
        )
    clash = sorted(set(res) & {*names, MEMBER})
    if clash:
        raise ValueError(f"summary names {clash} clash with batch leaf names.")


def _compute_chunks(
    program: ChunkProgram,
    plan: _Plan,
    results: list[dict[str, np.ndarray] | None],
    store: SweepStore | None,
    progress: bool,
) -> tuple[float, list[str]]:
    """Compute every chunk missing from ``results`` (filled in place), writing each to
    ``store`` as it finishes, with a progress bar counting failed members.

    Returns:
        The run time [s] (compilation excluded) and the names of the summaries.
    """
    from tqdm.auto import tqdm

    names = list(plan.columns)
    run_s = 0.0
    bar = tqdm(
        total=plan.n_chunks,
        initial=sum(r is not None for r in results),
        unit="chunk",
        desc="sweep",
        disable=not (progress and plan.writer),
        file=sys.stderr,
        dynamic_ncols=True,
    )
    n_failed = sum(int((~r["success"].astype(bool)).sum()) for r in results if r is not None)
    bar.set_postfix(failed=n_failed)
    keys: list[str] | None = next((list(r) for r in results if r is not None), None)
    try:
        for i, (start, stop) in enumerate(plan.bounds):
            if results[i] is not None:
                continue
            host = [plan.columns[k][start:stop] for k in names]
            first = program.compiled is None
            t0 = time.perf_counter()
            res = program(host)
            dt = time.perf_counter() - t0
            run_s += dt - (program.compile_s if first else 0.0)
            _check_summaries(i, res, keys, names)
            keys = list(res)
            results[i] = res
            n_failed += int((~res["success"]).sum())
            if store is not None:
                store.write_chunk(i, start, stop, res)
            bar.update(1)
            bar.set_postfix(failed=n_failed)
    finally:
        bar.close()
    assert keys is not None
    return run_s, keys
