"""Process-wide settings: the float64 policy (stated once, here and in README), XLA's CPU
loops and the threads of the CPU runtime (:func:`set_cpu_threads`).

tether_jax turns on ``jax_enable_x64`` when it is imported: orbits are 7e6 m and tethers
need millimetres, so float32 is never silently used. A user who really wants to keep
JAX's float32 default sets the environment variable ``TETHER_JAX_NO_X64=1`` before the
import; every public entry point that integrates or solves then raises ``RuntimeError``
through :func:`require_x64` instead of returning a degraded result.

XLA's CPU loops: an ODE solve is a ``while`` loop of microsecond kernels. Since jaxlib 0.7,
XLA on CPU runs a loop whose body moves more than a small byte threshold as a sequence of
separately dispatched kernels (thunks), each costing a fraction of a microsecond; below
the threshold it compiles the whole loop into one kernel. tether_jax raises that threshold
(``xla_cpu_small_while_loop_byte_threshold``, an XLA backend option, to 1e9 bytes) when it
is imported, by adding it to the environment variable ``XLA_FLAGS``, which XLA reads when
JAX starts its CPU backend at the first computation. Every solve here is a loop of such
small kernels, so their dispatch would dominate: in one kernel the slosh-tow solves and
the design gradients run several times faster, the deployed-chain orbits faster
(docs/performance.md, section "XLA's CPU loops in one kernel"). It changes how XLA
compiles loops, not the equations: rounding differs, so an adaptive solve
may take a slightly different step sequence (the tow over 1000 s at rtol 1e-11: angles
within 1.8e-10 rad of XLA's default). A library call in a loop (a matrix product sent to
YNNPACK, LAPACK) keeps that loop out, hence the written-out products in the replay adjoint
and the spatial tow. The setting applies to the whole process; a value already in
``XLA_FLAGS`` is left alone, and ``TETHER_JAX_KEEP_XLA_LOOPS=1`` set before the import
keeps XLA's default. Imported after JAX's first computation, tether_jax cannot change it
and warns.
"""

import os
import warnings

import jax

if os.environ.get("TETHER_JAX_NO_X64", "") != "1":
    jax.config.update("jax_enable_x64", True)

_LOOP_OPTION = "xla_cpu_small_while_loop_byte_threshold"
_LOOP_BYTES = 1_000_000_000


def _xla_flags_with_cpu_loops(flags: str) -> str:
    """``flags`` (an ``XLA_FLAGS`` value) with :data:`_LOOP_OPTION` added to its backend
    options (unchanged where the option is already there)."""
    if _LOOP_OPTION in flags:
        return flags
    key = "--xla_backend_extra_options="
    tokens = flags.split()
    option = f"{_LOOP_OPTION}={_LOOP_BYTES}"
    for i, tok in enumerate(tokens):
        if tok.startswith(key):
            tokens[i] = f"{tok},{option}" if tok != key else f"{key}{option}"
            break
    else:
        tokens.append(key + option)
    return " ".join(tokens)


def _set_cpu_loops() -> None:
    if os.environ.get("TETHER_JAX_KEEP_XLA_LOOPS", "") == "1":
        return
    flags = os.environ.get("XLA_FLAGS", "")
    if _LOOP_OPTION in flags:
        return
    from jax._src import xla_bridge

    if xla_bridge.backends_are_initialized():
        warnings.warn(
            "tether_jax was imported after JAX's first computation, so it could not set "
            f"XLA's {_LOOP_OPTION}: ODE solves on CPU run several times slower. Import "
            "tether_jax before computing with JAX (or put "
            f"--xla_backend_extra_options={_LOOP_OPTION}={_LOOP_BYTES} in XLA_FLAGS).",
            RuntimeWarning,
            stacklevel=3,
        )
        return
    os.environ["XLA_FLAGS"] = _xla_flags_with_cpu_loops(flags)


_set_cpu_loops()


class Float64Required(RuntimeError):
    """Raised by :func:`require_x64` where JAX runs in float32 mode."""


def require_x64() -> None:
    """Raise :class:`Float64Required` (a ``RuntimeError``) unless JAX runs in float64
    mode."""
    if not jax.config.jax_enable_x64:
        raise Float64Required(
            "tether_jax needs float64: unset TETHER_JAX_NO_X64 or call "
            "jax.config.update('jax_enable_x64', True) before using it."
        )


def set_cpu_threads(threads: int) -> None:
    """Create JAX's CPU runtime with ``threads`` worker threads (before any JAX computation).

    XLA on CPU runs the independent operations of one compiled program concurrently on a
    thread pool with one thread per core. For the small scalar programs of an ODE solve
    (microsecond kernels in a loop), handing work between threads can cost more than it
    saves, while compilation is slower with one thread. With XLA's loops in one kernel
    (module docstring) little is left to hand between threads, so one thread pays mainly
    with XLA's default loops (``TETHER_JAX_KEEP_XLA_LOOPS=1``). With several XLA host
    devices (a sharded batch) one thread serialises them: keep the default there
    (docs/performance.md, section "CPU threads and host devices"). Linux only.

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
