"""Train/val/test assignment by scene: an episode's split depends only on its scene seed
(the collection seed and episode index) and the split seed, so adding episodes never moves
existing ones between splits."""

from __future__ import annotations

import numpy as np

SPLITS = ("train", "val", "test")


def assign_split(collection_seed: int, episode_index: int, fractions: dict[str, float], split_seed: int) -> str:
    """Split name for one scene; `fractions` maps each of SPLITS to its share (summing to 1)."""
    if set(fractions) != set(SPLITS) or abs(sum(fractions.values()) - 1.0) > 1e-9 or min(fractions.values()) < 0:
        raise ValueError(f"split fractions must give {list(SPLITS)} non-negative shares summing to 1, got {fractions}")
    u = np.random.default_rng(np.random.SeedSequence([split_seed, collection_seed, episode_index])).random()
    edge = 0.0
    for name in SPLITS:
        edge += fractions[name]
        if u < edge:
            return name
    return SPLITS[-1]
