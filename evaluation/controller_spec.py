"""What a trial worker builds its controller from: a picklable recipe, in a module of its own so
that the evaluation loop, its worker processes and the ladder share it without importing each other."""

from __future__ import annotations

from dataclasses import dataclass

from evaluation.perturbed_expert import ExpertPerturbation, PerturbedExpertController
from pipeline.teleop.config import TeleopConfig


@dataclass(frozen=True)
class ControllerSpec:
    """Picklable recipe for a controller: the scripted expert or a checkpoint (+ registry variant)."""

    kind: str  # "expert" | "policy"
    checkpoint: str | None = None
    policy: str | None = None
    perturbation: ExpertPerturbation | None = None  # expert only: a rung of the learnability ladder

    def build(self, teleop: TeleopConfig):
        """The controller this recipe names, built in the calling process (a worker builds its own)."""
        from evaluation.controllers import ExpertController, PolicyController

        if self.kind == "expert":
            return PerturbedExpertController(teleop, self.perturbation) if self.perturbation else ExpertController(teleop)
        if self.kind == "policy" and self.checkpoint:
            return PolicyController(self.checkpoint, self.policy, teleop=teleop)
        raise ValueError(f"controller spec: kind must be 'expert' or 'policy' with a checkpoint, got {self}")

    def validate(self) -> None:
        """Check the checkpoint files and the variant without loading weights (before any worker starts)."""
        if self.kind == "expert":
            return
        from training.checkpoints import checked_checkpoint

        if not self.checkpoint:
            raise ValueError(f"controller spec: a policy needs a checkpoint, got {self}")
        checked_checkpoint(self.checkpoint, self.policy)
