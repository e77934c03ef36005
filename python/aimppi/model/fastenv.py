"""The process settings that make CPU training and the PyTorch reference fast.

`configure()` runs once, when `aimppi.model` is first imported, in the same
process (nothing is restarted). It must act before numpy or torch is imported
(both load libblas.so.3); if a BLAS is already loaded it leaves the BLAS as
it is and says so in its result. (`python3 -m aimppi.model.train` and the
other commands import aimppi.model first.)

Two settings, each chosen by an environment variable:

* AIMPPI_BLAS: which BLAS Debian's python3-torch gets for libblas.so.3.
  - "openblas" (default): the OpenBLAS of libopenblas0-pthread
    (/usr/lib/x86_64-linux-gnu/openblas-pthread) when it is installed, loaded
    before torch so that torch's libblas.so.3 resolves to it (matrix products
    about 15x faster than the reference BLAS), with OPENBLAS_NUM_THREADS=1
    unless set: torch's own thread count decides the parallelism.
  - "system": whatever the libblas.so.3 alternative points to.
  - a directory: its libblas.so.3 (and liblapack.so.3 when present).
  OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE are removed for OpenBLAS: they slow
  the current OpenBLAS (shared/reference/toolchain_notes.md).
* AIMPPI_MALLOC: "tuned" (default) keeps big blocks in glibc's heap instead
  of mmapping and page-faulting every large temporary tensor afresh
  (measured: a 2M-element multiply 27 ms -> 1 ms); "system" leaves malloc as
  it is.
"""
import ctypes
import ctypes.util
import os

OPENBLAS_DIR = "/usr/lib/x86_64-linux-gnu/openblas-pthread"
STRIPPED = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
# glibc's mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD = -1, -2, -3

_applied = None
# The environment before configure() changed it (for child processes that
# must not inherit the changes, e.g. the C++ side of reference/bench.py).
ORIGINAL_ENV = dict(os.environ)


def _load_blas(choice):
    if choice == "system":
        return "system"
    directory = OPENBLAS_DIR if choice == "openblas" else choice
    blas = os.path.join(directory, "libblas.so.3")
    if not os.path.isfile(blas):
        return "system (no %s)" % blas
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    for k in STRIPPED:
        os.environ.pop(k, None)
    ctypes.CDLL(blas, mode=ctypes.RTLD_GLOBAL)
    lapack = os.path.join(directory, "liblapack.so.3")
    if os.path.isfile(lapack):
        ctypes.CDLL(lapack, mode=ctypes.RTLD_GLOBAL)
    return blas


def _tune_malloc(choice):
    if choice == "system":
        return "system"
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    ok = libc.mallopt(_M_TRIM_THRESHOLD, ctypes.c_int(2**31 - 1)) == 1
    ok &= libc.mallopt(_M_TOP_PAD, ctypes.c_int(1 << 30)) == 1
    # glibc caps the mmap threshold (32 MiB on 64-bit systems): ask for the cap.
    ok &= libc.mallopt(_M_MMAP_THRESHOLD, ctypes.c_int(32 << 20)) == 1
    return "tuned" if ok else "system (mallopt refused)"


def _loaded_blas():
    """The BLAS library already mapped into this process, or None."""
    try:
        with open("/proc/self/maps") as f:
            for line in f:
                path = line.rsplit(None, 1)[-1]
                name = os.path.basename(path)
                if name.startswith(("libblas.so", "libopenblas")):
                    return path
    except OSError:
        pass
    return None


def configure():
    """Applies AIMPPI_BLAS and AIMPPI_MALLOC once; returns what was done:
    {"blas": library or "system", "malloc": "tuned" or "system"}."""
    global _applied
    if _applied is not None:
        return _applied
    blas_choice = os.environ.get("AIMPPI_BLAS", "openblas")
    malloc_choice = os.environ.get("AIMPPI_MALLOC", "tuned")
    loaded = _loaded_blas()
    if loaded is not None and blas_choice != "system":
        # numpy or torch came first and brought the libblas.so.3 alternative:
        # the choice cannot apply any more.
        blas = "unchanged (already loaded: %s)" % loaded
    else:
        blas = _load_blas(blas_choice)
    _applied = {"blas": blas, "malloc": _tune_malloc(malloc_choice)}
    return _applied
