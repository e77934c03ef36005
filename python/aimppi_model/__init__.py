"""aimppi's generative predictor (GARPM): a downsized, ego-conditioned SMART.

The architecture is defined in docs/model_spec.md; the C++ engine implements
the same contract and is checked against the fixtures that export.py writes.
"""
