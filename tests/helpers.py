"""Test helpers shared across test modules."""

import numpy as np

from pipeline.sim.config import WorldConfig
from pipeline.sim.scene import Scene
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.operator import ScriptedOperator, TeleopConfig, home_pose


def make_world(config: WorldConfig, scene: Scene, teleop: TeleopConfig, seed: int = 0) -> tuple[ChimeWorld, ScriptedOperator]:
    """A reset world and an operator whose obstacle snapshot matches the reset pose."""
    world = ChimeWorld(config, scene)
    world.reset(home_pose(teleop))
    return world, ScriptedOperator(world, teleop, np.random.default_rng(seed))


def run_commands(world: ChimeWorld, commands: np.ndarray) -> list:
    """Step `commands` (T, 12) rad and return the contact events."""
    for q in commands:
        world.step(q)
    return world.events()


def fit(policy, batch: dict, steps: int, lr: float = 1e-3) -> list[float]:
    """Adam on one fixed (normalised) batch; the loss after every step."""
    import torch

    optimizer = torch.optim.Adam(policy.parameters(), lr=lr)
    losses = []
    for _ in range(steps):
        loss, _ = policy.forward(batch)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(loss.item())
    return losses
