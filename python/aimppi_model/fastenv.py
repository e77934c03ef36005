"""Process environment that makes CPU training ~10x faster on this machine.

Two things, both set before the interpreter starts (so the CLIs re-exec
themselves once):
* glibc malloc returns large blocks to the OS by default, so every big
  temporary tensor is freshly mmapped and page-faulted; raising the mmap and
  trim thresholds keeps them in the heap (measured: a 2M-element multiply
  27 ms -> 1 ms).
* Debian's python3-torch calls libblas.so.3, which by default is the
  reference BLAS; when libopenblas0-pthread is installed its directory is
  put first (matrix products ~15x faster). OpenBLAS gets one thread: the
  torch thread count (train.py --threads) decides the parallelism.
"""
import os
import sys

_MALLOC = {"MALLOC_MMAP_THRESHOLD_": "4294967296", "MALLOC_TRIM_THRESHOLD_": "68719476736",
           "MALLOC_TOP_PAD_": "1073741824"}
_OPENBLAS = "/usr/lib/x86_64-linux-gnu/openblas-pthread"


def reexec_fast(module):
    """Re-run `python -m module argv...` with the fast environment (once)."""
    if os.environ.get("AIMPPI_FASTENV") == "1":
        return
    env = dict(os.environ, AIMPPI_FASTENV="1", OPENBLAS_NUM_THREADS="1", **_MALLOC)
    if os.path.isdir(_OPENBLAS):
        env["LD_LIBRARY_PATH"] = _OPENBLAS + os.pathsep + env.get("LD_LIBRARY_PATH", "")
    os.execve(sys.executable, [sys.executable, "-m", module] + sys.argv[1:], env)
