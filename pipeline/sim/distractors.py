"""Visual distractor objects (evaluation only): coloured shapes behind and beside the rack that
appear in the camera image but never collide, so they test perception and nothing else."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

SHAPES = ("box", "sphere", "cylinder")


@dataclass(frozen=True)
class Distractor:
    """A visual-only object placed in the scene (never collides): shape, world position (m), MuJoCo size (m),
    colour."""

    shape: str  # one of SHAPES
    position_m: tuple[float, float, float]  # world frame
    size_m: tuple[float, float, float]  # MuJoCo geom size (half-extents / radius, half-height)
    rgba: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"distractor shape: expected one of {SHAPES}, got {self.shape!r}")

    def to_dict(self) -> dict:
        """The distractor as JSON values."""
        return asdict(self)

    def mjcf(self, index: int) -> str:
        """The MJCF geom of this distractor, named `distractor<index>`."""
        size = {"box": self.size_m, "sphere": self.size_m[:1], "cylinder": self.size_m[:2]}[self.shape]
        return (
            f'<geom name="distractor{index}" class="visual" type="{self.shape}" pos="{" ".join(f"{v:.6g}" for v in self.position_m)}" '
            f'size="{" ".join(f"{v:.6g}" for v in size)}" rgba="{" ".join(f"{v:.4g}" for v in self.rgba)}"/>'
        )


def sample_distractors(count: int, rack_position_m: tuple[float, float, float], rng: np.random.Generator) -> tuple[Distractor, ...]:
    """`count` objects 12-30 cm behind the crossbar's x or beside the frame, 0.35-1.1 m high."""
    out = []
    for _ in range(count):
        shape = SHAPES[int(rng.integers(len(SHAPES)))]
        behind = bool(rng.random() < 0.6)
        x = rack_position_m[0] + (rng.uniform(0.12, 0.30) if behind else rng.uniform(-0.05, 0.1))
        y = rng.uniform(-0.3, 0.3) if behind else float(rng.choice([-1.0, 1.0])) * rng.uniform(0.3, 0.4)
        z = rng.uniform(0.35, 1.1)
        size = tuple(float(v) for v in rng.uniform(0.02, 0.06, 3))
        rgba = (*(float(v) for v in rng.uniform(0.1, 1.0, 3)), 1.0)
        out.append(Distractor(shape, (float(x), float(y), float(z)), size, rgba))
    return tuple(out)
