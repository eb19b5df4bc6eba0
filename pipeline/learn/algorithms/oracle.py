"""Ref+Oracle's algorithm: meta-SAC's loss with z from the true fault (an upper bound).

The latent is the extrinsics network's output on the privileged fault vector (RMA's teacher):
per sample in the loss, per step in the collectors (the exploration policy runs the network
before the actor). No context encoder, KL or recognizer: the oracle knows the fault and its leg.
The env writes the vector only for this algorithm (``privileged``), and the buffers keep it.
"""

from __future__ import annotations

from tensordict.nn import TensorDictSequential

from modules.extrinsics import make_extrinsics
from pipeline.learn.algorithms import register
from pipeline.learn.algorithms.meta_sac import MetaSAC
from pipeline.world.errors import ConfigError


@register
class OracleSAC(MetaSAC):
    name = "oracle"
    trains_context = False
    knows_the_fault = True

    @classmethod
    def check_config(cls, cfg) -> None:
        super().check_config(cfg)
        if getattr(cfg, "latent_source", "context") != "oracle":
            raise ConfigError("loss oracle reads z from the true fault; valid: --latent-source oracle "
                              "(python -m recipes.oracle)")

    def exploration_policy(self) -> TensorDictSequential:
        return TensorDictSequential(make_extrinsics(self.agent.extrinsics), self.agent.actor)
