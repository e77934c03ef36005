"""Where the package finds the project's files: the source tree's root, the
shipped model and the aimppi program. Thread-safe (pure functions)."""
import os
import shutil
import sys

_PKG = os.path.dirname(os.path.abspath(__file__))


def source_root():
    """The project's root when the package runs from its source tree
    (python/aimppi), else None."""
    root = os.path.normpath(os.path.join(_PKG, "..", ".."))
    return root if os.path.isfile(os.path.join(root, "models", "garpm.safetensors")) else None


def default_model():
    """The shipped predictor: $AIMPPI_MODEL, else models/garpm.safetensors of
    the source tree, else <prefix>/share/aimppi/models/garpm.safetensors of
    the installation that holds this package (or of sys.prefix)."""
    env = os.environ.get("AIMPPI_MODEL")
    if env:
        return env
    root = source_root()
    if root:
        return os.path.join(root, "models", "garpm.safetensors")
    # Installed by CMake: <prefix>/lib/python3.X/dist-packages/aimppi beside
    # <prefix>/share/aimppi/models.
    prefix = os.path.normpath(os.path.join(_PKG, "..", "..", "..", ".."))
    for base in (prefix, sys.prefix):
        path = os.path.join(base, "share", "aimppi", "models", "garpm.safetensors")
        if os.path.isfile(path):
            return path
    return os.path.join(sys.prefix, "share", "aimppi", "models", "garpm.safetensors")


def default_exe():
    """The aimppi program: $AIMPPI_EXE, else build/release/apps/aimppi of the
    source tree, else `aimppi` on PATH (None if there is none)."""
    env = os.environ.get("AIMPPI_EXE")
    if env:
        return env
    root = source_root()
    if root:
        built = os.path.join(root, "build", "release", "apps", "aimppi")
        if os.path.isfile(built):
            return built
    return shutil.which("aimppi")
