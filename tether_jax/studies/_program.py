"""The chunk program: one compiled function that evaluates a chunk of members, its batch
axis sharded over the devices (``shard_map`` or a sharded ``jit``), compiled ahead of
time on the first chunk."""

from __future__ import annotations

import time
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

# Frames between the fallback warning and the caller of run_sweep, whose line it names:
# ChunkProgram._compile_first, ChunkProgram.__call__, _compute_chunks, run_sweep.
_CALLER_OF_RUN_SWEEP = 5


def default_devices() -> list[jax.Device]:
    """All JAX devices, in a stable order (the global ones after ``jax.distributed``)."""
    return list(jax.devices())


def _pad(arr: np.ndarray, size: int) -> np.ndarray:
    """``arr`` with its last member repeated up to ``size`` members."""
    if arr.shape[0] == size:
        return arr
    return np.concatenate([arr, np.repeat(arr[-1:], size - arr.shape[0], axis=0)])


class ChunkProgram:
    """The compiled, sharded chunk function (members vmapped, or mapped ``member_batch``
    at a time); compiled on first use.

    Called with a chunk's host leaves (in ``treedef`` order, at most ``padded`` members),
    it pads them to ``padded`` members, runs, gathers the outputs to this process and
    returns the summaries of the chunk's own members as host arrays.
    """

    def __init__(
        self,
        fn,
        static,
        treedef,
        padded: int,
        devices: Sequence[jax.Device],
        partition: str,
        member_batch: int,
        compiler_options: Mapping[str, Any] | None,
    ):
        self.fn, self.static, self.treedef = fn, static, treedef
        self.member_batch = int(member_batch)
        self.compiler_options = None if compiler_options is None else dict(compiler_options)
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
        return jax.lax.map(
            lambda d: self._member(eqx.combine(d, self.static)),
            dynamic,
            batch_size=min(self.member_batch, local),
        )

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

    def _compile_first(self, leaves) -> None:
        """Resolve ``"auto"``, compile, and record the partition and the compile time."""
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
                    stacklevel=_CALLER_OF_RUN_SWEEP,
                )
                mode = "gspmd"
        if self.compiled is None:
            self.compiled = self._compile(leaves, mode)
        self.partition = mode
        self.compile_s = time.perf_counter() - t0

    def __call__(self, host_leaves: list[np.ndarray]) -> dict[str, np.ndarray]:
        n = host_leaves[0].shape[0]
        leaves = [self._place(_pad(h, self.padded)) for h in host_leaves]
        if self.compiled is None:
            self._compile_first(leaves)
        out = self.compiled(leaves)
        if jax.process_count() > 1:  # gather the shards held by other hosts
            from jax.experimental import multihost_utils

            out = multihost_utils.process_allgather(out, tiled=True)
        return {k: np.asarray(v)[:n] for k, v in out.items()}
