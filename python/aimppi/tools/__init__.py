"""Python tools of aimppi: readers of the simulator's episode logs and data
sets (numpy only) and an episode renderer (matplotlib, Agg backend)."""

from .episode import Episode, load_episode, load_manifest, iter_dataset  # noqa: F401
