"""aimppi's generative predictor (GARPM): a downsized, ego-conditioned SMART.

The architecture is defined in docs/model_spec.md; the C++ engine implements
the same contract and is checked against the fixtures that export.py writes.
"""

from . import fastenv

# Before any submodule imports torch (fastenv.py: the BLAS and malloc choice).
fastenv.configure()
