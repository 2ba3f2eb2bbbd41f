"""Process-wide settings: the float64 policy (stated once, here and in README) and the
threads of the CPU runtime (:func:`set_cpu_threads`).

tether_jax turns on ``jax_enable_x64`` when it is imported: orbits are 7e6 m and tethers
need millimetres, so float32 is never silently used. A user who really wants to keep
JAX's float32 default sets the environment variable ``TETHER_JAX_NO_X64=1`` before the
import; every public entry point that integrates or solves then raises ``RuntimeError``
through :func:`require_x64` instead of returning a degraded result.
"""

import os

import jax

if os.environ.get("TETHER_JAX_NO_X64", "") != "1":
    jax.config.update("jax_enable_x64", True)


def require_x64() -> None:
    """Raise ``RuntimeError`` unless JAX runs in float64 mode."""
    if not jax.config.jax_enable_x64:
        raise RuntimeError(
            "tether_jax needs float64: unset TETHER_JAX_NO_X64 or call "
            "jax.config.update('jax_enable_x64', True) before using it."
        )


def set_cpu_threads(threads: int) -> None:
    """Create JAX's CPU runtime with ``threads`` worker threads (before any JAX computation).

    XLA on CPU runs the independent operations of one compiled program concurrently on a
    thread pool with one thread per core. For the small scalar programs of an ODE solve
    (microsecond kernels in a loop), handing work between threads costs more than it
    saves. On 2 cores, one XLA host device, the tow design (``bench_tow.py --gradient-only
    --cpu-devices 1 [--cpu-threads 1]``, 4 alternating runs each) ran with one thread:
    forward evaluation 5.0-5.8 against 6.6-6.8 ms, the optimiser's forward-mode Jacobian
    48-51 against 67-87 ms, the replay gradient 23-24 against 33-38 ms; first calls
    (compilation) took 1.2-1.5x longer. With several XLA host devices (a sharded batch)
    one thread serialises them: keep the default there (docs/performance.md). Linux only.

    The pool is sized from the CPU affinity when the runtime starts: this restricts the
    calling thread to the first ``threads`` cores of its affinity while JAX starts its CPU
    backend, then restores it.

    Args:
        threads: 1 up to the number of cores this process may use.

    Raises:
        RuntimeError: JAX's backends are already initialised (call this first), or no
            ``os.sched_setaffinity`` (not Linux).
        ValueError: ``threads`` out of range.
    """
    if not hasattr(os, "sched_setaffinity"):
        raise RuntimeError("set_cpu_threads needs os.sched_setaffinity (Linux).")
    cores = sorted(os.sched_getaffinity(0))
    if not isinstance(threads, int) or not 1 <= threads <= len(cores):
        raise ValueError(f"`threads` must be an int in [1, {len(cores)}], got {threads!r}.")
    from jax._src import xla_bridge

    if xla_bridge.backends_are_initialized():
        raise RuntimeError("set_cpu_threads must be called before JAX's first computation "
                           "(its backends are already initialised).")
    os.sched_setaffinity(0, cores[:threads])
    try:
        jax.devices("cpu")
    finally:
        os.sched_setaffinity(0, cores)
