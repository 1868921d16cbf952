"""Run a command with numpy computing as on another CPU: ``python scripts/other_cpu.py CMD [ARGS ...]``.

Across machines our results differ in their last bits through numpy alone
(pybullet's and Python's own float arithmetic do not depend on the CPU's
SIMD level), in two places, each with a documented run-time switch:

* BLAS/LAPACK (``@``, ``np.linalg.solve``, ``np.dot``): numpy's wheels ship
  OpenBLAS built with ``DYNAMIC_ARCH``, which picks its kernels for the CPU
  at load time; ``OPENBLAS_CORETYPE=Prescott`` makes it load the SSE3
  kernels of an old Intel core instead (e.g. Haswell → the Prescott family).
* numpy's own SIMD loops (``exp``, ``log1p``, ``tanh``, ...): dispatched per CPU
  feature; ``NPY_DISABLE_CPU_FEATURES`` turns the highest level off (AVX-512:
  ``X86_V4`` in numpy 2, the ``AVX512*`` features before).

The script checks that both switches act here (numpy's BLAS is OpenBLAS and
reports another core name under the variable; the disabled features were
on) and says so, exits with status 2 if one does not, then runs the command
with both set. ``scripts/test_numerics.sh`` uses it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

CORETYPE = "Prescott"
_PROBE = r"""
import ctypes, json
name = None
try:
    from numpy._core._multiarray_umath import __cpu_features__  # numpy >= 2
except ImportError:
    from numpy.core._multiarray_umath import __cpu_features__
with open("/proc/self/maps") as f:
    libs = sorted({line.split()[-1] for line in f if "openblas" in line.lower() and ".so" in line})
for lib in libs:
    handle = ctypes.CDLL(lib)
    for symbol in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename64_",
                   "openblas_get_corename"):
        if hasattr(handle, symbol):
            fn = getattr(handle, symbol)
            fn.restype = ctypes.c_char_p
            name = fn().decode()
            break
print(json.dumps({"openblas": libs, "core": name, "features": {k: bool(v) for k, v in __cpu_features__.items()}}))
"""


def probe(env: dict[str, str]) -> dict:
    """OpenBLAS libraries, core name and CPU features numpy sees in a fresh interpreter with ``env``."""
    out = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def other_cpu_env(base: dict[str, str]) -> tuple[dict[str, str], list[str]]:
    """The environment of another CPU and what it changes; ``SystemExit(2)`` when a switch does nothing."""
    here = probe(base)
    if not here["openblas"] or here["core"] is None:
        raise SystemExit(f"error: numpy's BLAS is not OpenBLAS here ({here['openblas']}): OPENBLAS_CORETYPE "
                         "would do nothing; use another switch of your BLAS")
    avx512 = [k for k in ("X86_V4",) if here["features"].get(k)] or sorted(
        k for k, on in here["features"].items() if on and k.startswith("AVX512"))
    env = {**base, "OPENBLAS_CORETYPE": CORETYPE}
    if avx512:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(avx512)
    there = probe(env)
    if there["core"] == here["core"]:
        raise SystemExit(f"error: OPENBLAS_CORETYPE={CORETYPE} leaves OpenBLAS on core {here['core']}")
    still = [k for k in avx512 if there["features"].get(k)]
    if still:
        raise SystemExit(f"error: NPY_DISABLE_CPU_FEATURES left {still} on")
    notes = [f"OpenBLAS core {here['core']} -> {there['core']} (OPENBLAS_CORETYPE={CORETYPE})",
             (f"numpy SIMD features off: {' '.join(avx512)} (NPY_DISABLE_CPU_FEATURES)" if avx512 else
              "numpy SIMD: no AVX-512 level to turn off on this CPU (its loops already differ from AVX-512's)")]
    return env, notes


def main(argv: list[str]) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if argv else 2
    env, notes = other_cpu_env(dict(os.environ))
    for n in notes:
        print(f"[other CPU] {n}", flush=True)
    return subprocess.call(argv, env=env)


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
