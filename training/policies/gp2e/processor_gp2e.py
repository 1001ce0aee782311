"""GP2E pre/post-processing (the shared normalisation pipeline; LeRobot looks it up by this name)."""

from training.policies.processors import make_segment_processors as make_gp2e_pre_post_processors

__all__ = ["make_gp2e_pre_post_processors"]
