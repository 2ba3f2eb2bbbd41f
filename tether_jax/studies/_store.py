"""A sweep's output folder: the fingerprint and manifest, the chunk files it resumes
from, the final dataset (assembled from the chunks, written atomically as netCDF or
Zarr v3) and :func:`load_sweep`.

Layout of ``out_dir``: ``sweep.json`` (the manifest), ``chunks/chunk_NNNNN.nc`` (one
netCDF file per finished chunk) and ``sweep.nc`` or ``sweep.zarr`` (the final dataset).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import jax
import numpy as np

from ._batch import MEMBER

MANIFEST = "sweep.json"
DATASET = "sweep.nc"
DATASETS = {"netcdf": DATASET, "zarr": "sweep.zarr"}
"""File name of the final dataset in ``out_dir`` for each output ``format``."""
CHUNK_DIR = "chunks"
_FORMAT = 1  # bump when the on-disk layout changes: old folders are then refused


class SweepMismatchError(ValueError):
    """``out_dir`` holds chunks of a different sweep; nothing is mixed, nothing is written."""


# --------------------------------------------------------------------------- fingerprint


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _canonical(obj: Any) -> str:
    """Compact JSON with sorted keys (the form hashed and stored as an attribute)."""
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


# --------------------------------------------------------------------------- files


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


# --------------------------------------------------------------------------- datasets


def _dims(name: str, arr: np.ndarray) -> tuple[str, ...]:
    return (MEMBER, *(f"{name}_dim{i}" for i in range(1, arr.ndim)))


def _to_attr(value: Any) -> Any:
    if isinstance(value, bool | np.bool_):
        return int(value)
    if isinstance(value, int | float | str | np.integer | np.floating):
        return value
    return _canonical(value)


def assemble_dataset(
    columns: Mapping[str, np.ndarray],
    results: Sequence[Mapping[str, np.ndarray]],
    keys: Sequence[str],
    fingerprint: str,
    identity: Any,
    attrs: Mapping[str, Any] | None,
):
    """The sweep's :class:`xarray.Dataset`: the summaries ``keys`` of every chunk's
    ``results`` concatenated along ``member``, the batch ``columns`` as coordinates."""
    import xarray as xr

    data = {k: np.concatenate([r[k] for r in results]) for k in keys}
    data["success"] = data["success"].astype(bool)
    n = next(iter(columns.values())).shape[0]
    coords = {MEMBER: np.arange(n)}
    coords.update({k: (_dims(k, v), v) for k, v in columns.items()})
    n_failed = int((~data["success"]).sum())
    ds_attrs = {"fingerprint": fingerprint, "n_failed": n_failed, "identity": _canonical(identity)}
    ds_attrs.update({k: _to_attr(v) for k, v in (attrs or {}).items()})
    return xr.Dataset({k: (_dims(k, v), v) for k, v in data.items()}, coords=coords, attrs=ds_attrs)


# --------------------------------------------------------------------------- the folder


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


class SweepStore:
    """The output folder of one sweep (fingerprint ``fingerprint``).

    Every process reads it; only the writer (process 0) writes to it.
    """

    def __init__(self, out: Path, fingerprint: str, writer: bool):
        self.out, self.fingerprint, self.writer = out, fingerprint, writer
        self.chunk_dir = out / CHUNK_DIR

    @classmethod
    def open(
        cls,
        out_dir: str | os.PathLike,
        *,
        fingerprint: str,
        n_members: int,
        chunk_size: int,
        n_chunks: int,
        identity: Any,
        writer: bool,
    ) -> SweepStore:
        """Check that ``out_dir`` is new or holds this sweep; the writer then creates it,
        removes the temporary files an interrupted run left, and writes the manifest.

        Raises:
            SweepMismatchError: ``out_dir`` holds another sweep, or chunks without a
                manifest, or an unreadable manifest.
        """
        manifest = {
            "format": _FORMAT,
            "fingerprint": fingerprint,
            "n_members": n_members,
            "chunk_size": chunk_size,
            "n_chunks": n_chunks,
            "identity": identity,
        }
        store = cls(Path(out_dir), fingerprint, writer)
        _check_manifest(store.out, manifest)
        if writer:
            store._prepare(manifest)
        return store

    def _prepare(self, manifest: dict[str, Any]) -> None:
        out = self.out
        self.chunk_dir.mkdir(parents=True, exist_ok=True)
        for stale in self.chunk_dir.glob(".chunk_*.tmp-*"):
            stale.unlink(missing_ok=True)
        for stale in (*out.glob(".sweep.*.tmp-*"), *out.glob(".sweep.zarr.old-*")):
            if stale.is_dir():
                shutil.rmtree(stale)
            else:
                stale.unlink(missing_ok=True)
        if not (out / MANIFEST).exists():
            _atomic_write_bytes(out / MANIFEST, (json.dumps(manifest, indent=1) + "\n").encode())

    def _chunk_path(self, i: int) -> Path:
        return self.chunk_dir / f"chunk_{i:05d}.nc"

    def resume(self, bounds: Sequence[tuple[int, int]]) -> list[dict[str, np.ndarray] | None]:
        """The summaries of every finished chunk (``None`` for the others); chunk ``i``
        holds members ``bounds[i] = (start, stop)``.

        Raises:
            SweepMismatchError: a chunk file is unreadable or belongs to another sweep.
        """
        results: list[dict[str, np.ndarray] | None] = [None] * len(bounds)
        for i, (start, stop) in enumerate(bounds):
            path = self._chunk_path(i)
            if path.exists():
                ds = _load_dataset(path)
                if (
                    ds.attrs.get("fingerprint") != self.fingerprint
                    or int(ds.attrs.get("start", -1)) != start
                    or int(ds.attrs.get("stop", -1)) != stop
                ):
                    raise SweepMismatchError(
                        f"chunk file {str(path)!r} does not belong to this sweep (its "
                        "fingerprint or member range differs); delete the folder or use another."
                    )
                results[i] = {k: ds[k].values for k in ds.data_vars}
        return results

    def write_chunk(self, i: int, start: int, stop: int, res: Mapping[str, np.ndarray]) -> None:
        """Write chunk ``i`` (members ``start:stop``) atomically; the writer only."""
        if not self.writer:
            return
        import xarray as xr

        ds = xr.Dataset(
            {k: (_dims(k, v), v) for k, v in res.items()},
            coords={MEMBER: np.arange(start, stop)},
            attrs={"fingerprint": self.fingerprint, "chunk": i, "start": start, "stop": stop},
        )
        _atomic_write_dataset(ds, self._chunk_path(i))

    def write_dataset(self, dataset, format: str) -> Path:
        """Write the final dataset atomically (the writer) and return its path; with
        several processes, return once it is on disk."""
        path = self.out / DATASETS[format]
        if self.writer:
            if format == "zarr":
                _atomic_write_zarr(dataset, path)
            else:
                _atomic_write_dataset(dataset, path)
        if jax.process_count() > 1:
            from jax.experimental import multihost_utils

            multihost_utils.sync_global_devices(f"tether_jax sweep {self.fingerprint} written")
        return path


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
