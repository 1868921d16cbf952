"""One compute thread per process for torch and JAX (SPEC §7: run one process per core).

torch is set with ``torch.set_num_threads``. JAX (the SBX agents) reads its
CPU threading from ``XLA_FLAGS`` once, when its backend starts (the first
array op), so :func:`set_jax_threads` must run before that; a process started
by a scheduler (the study's Ray workers) gets :data:`JAX_WORKER_ENV` in its
environment instead. Measured here: a loop of 1024² matmuls took 1.70 CPU-s
in 0.90 wall-s with XLA's default Eigen thread pool (two cores busy) and 1.44
CPU-s in 1.50 wall-s with :data:`XLA_SINGLE_THREAD_FLAGS`.
"""

from __future__ import annotations

import os
import sys

#: XLA flags for one compute thread on CPU (Eigen's intra-op pool off).
XLA_SINGLE_THREAD_FLAGS = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"
#: Environment variables of a worker process whose JAX should run on one CPU thread.
JAX_WORKER_ENV = {"XLA_FLAGS": XLA_SINGLE_THREAD_FLAGS, "JAX_PLATFORMS": "cpu"}


def _jax_started() -> bool:
    """Whether JAX's backend is already up (its thread settings are then fixed for this process)."""
    if "jax" not in sys.modules:
        return False
    from jax._src import xla_bridge  # noqa: PLC0415

    return bool(xla_bridge.backends_are_initialized())


def jax_single_threaded() -> bool:
    """Whether this process's ``XLA_FLAGS`` hold every flag of :data:`XLA_SINGLE_THREAD_FLAGS`."""
    given = os.environ.get("XLA_FLAGS", "").split()
    return all(flag in given for flag in XLA_SINGLE_THREAD_FLAGS.split())


def set_jax_threads(threads: int) -> None:
    """Run JAX on one CPU thread when ``threads == 1`` (more: XLA's default, every core).

    Adds the missing :data:`XLA_SINGLE_THREAD_FLAGS` to ``XLA_FLAGS`` and sets
    ``JAX_PLATFORMS=cpu`` if unset. If JAX's backend already started without
    them, that cannot change any more: ``RuntimeError`` saying what to set.
    """
    if threads != 1 or jax_single_threaded():
        return
    if _jax_started():
        raise RuntimeError(f"JAX started before one thread was asked for: start the process with "
                           f"XLA_FLAGS='{XLA_SINGLE_THREAD_FLAGS}' (or pass torch_threads=None to keep JAX's setting)")
    given = os.environ.get("XLA_FLAGS", "").split()
    os.environ["XLA_FLAGS"] = " ".join([*given, *(f for f in XLA_SINGLE_THREAD_FLAGS.split() if f not in given)])
    os.environ.setdefault("JAX_PLATFORMS", "cpu")


def set_torch_threads(threads: int) -> None:
    """``torch.set_num_threads(threads)``."""
    import torch  # noqa: PLC0415

    torch.set_num_threads(int(threads))


__all__ = ["JAX_WORKER_ENV", "XLA_SINGLE_THREAD_FLAGS", "jax_single_threaded", "set_jax_threads",
           "set_torch_threads"]
