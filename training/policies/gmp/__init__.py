"""GMP: Guided-Self-Attention encoder + mixture-density action head (the paper's policy).

Importing this package registers the `gmp` policy type with LeRobot, so
`lerobot-train --policy.discover_packages_path=training.policies.gmp --policy.type=gmp` works.
"""

from training.policies.gmp.configuration_gmp import GMPConfig
from training.policies.gmp.modeling_gmp import GMPPolicy
from training.policies.gmp.processor_gmp import make_gmp_pre_post_processors

__all__ = ["GMPConfig", "GMPPolicy", "make_gmp_pre_post_processors"]
