"""aimppi: active interaction-aware MPPI planning (docs/python.md).

The compiled engine is `aimppi._core` (built by the project's CMake with
pybind11); its planner is re-exported here. The pure-Python parts:
`aimppi.sim` (episodes in the simulator), `aimppi.sweep` (evaluations on
Dask), `aimppi.model` (the predictor's training and export; needs torch),
`aimppi.reference` (the PyTorch planning cycle; needs torch) and
`aimppi.tools` (log readers, renderer, figures).
"""
import pkgutil

# The compiled module is built into the build tree's python/aimppi/, this
# file lives in the source tree's: both folders make the one package when
# both are on sys.path (an installed package has them in one folder).
__path__ = pkgutil.extend_path(__path__, __name__)

try:
    from ._core import (Plan, Planner, Scene, option_table, options_from_dict,  # noqa: F401
                        options_to_dict, __version__)
    from . import _core as _c, paths as _paths
    _c._set_default_model(_paths.default_model())
except ImportError as _e:  # the pure-Python parts work without the build
    _core_error = _e

    def __getattr__(name):
        if name in ("Planner", "Plan", "Scene", "option_table", "options_from_dict",
                    "options_to_dict", "__version__"):
            raise ImportError("aimppi._core is not built or not on sys.path (build the "
                              "project, then add build/release/python): %s" % _core_error)
        raise AttributeError(name)
