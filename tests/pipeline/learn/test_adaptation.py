"""Algorithm 2 at evaluation (``pipeline.learn.adaptation.Adaptive``): each robot's z and leg from its
own context."""

import torch

from pipeline.envs.stack import make_env
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.agent import Agent
from pipeline.learn.buffers import transition_dim
from pipeline.world import keys
from pipeline.world.faults import parse_stuck
from pipeline.world.robots import make_robot
from tests.pipeline.learn.test_meta_sac import SMALL


class _SignReader(torch.nn.Module):
    """A recognizer that names FL when z's first dimension is above ``threshold``, FR otherwise."""

    def __init__(self, threshold: float):
        super().__init__()
        self.threshold = threshold

    def forward(self, z):
        first = z[..., 0] > self.threshold
        logits = torch.full((*z.shape[:-1], 4), -10.0)
        logits[..., 0] = torch.where(first, 10.0, -10.0)
        logits[..., 1] = torch.where(first, -10.0, 10.0)
        return logits


def test_algorithm_2_reads_each_robots_own_context_swapping_two_robots_swaps_z_and_leg():
    """The evaluation's side of the recognizer (training's is in test_meta_sac): Algorithm 2's z and
    predicted leg for robot i come from robot i's context alone."""
    from tensordict import TensorDict

    torch.manual_seed(0)
    agent = Agent(SMALL)
    steps, obs = 4, keys.STATE_DIM
    g = torch.Generator().manual_seed(1)
    transitions = [torch.randn(2, transition_dim(obs, 12), generator=g) for _ in range(steps)]
    loc, _ = agent.posterior(torch.stack(transitions, -2))
    agent.recognizer = _SignReader(float(loc[:, 0].mean()))  # the two robots' contexts: two legs

    def adapt(rows):
        controller = Adaptive(agent, adapt_steps=steps)
        controller.reset(make_env(make_robot("a1"), fault=[parse_stuck(["FL_knee=1.2"])] * 2, num_envs=2))
        for t in transitions:
            t = t[rows]
            after = {keys.REWARD: t[:, obs + 12:obs + 13], keys.OBSERVATION_ACTOR: t[:, -obs:]}
            now = {keys.OBSERVATION_ACTOR: t[:, :obs], keys.ACTION: t[:, obs:obs + 12]}
            td = TensorDict({**now, "next": after}, batch_size=[2])
            controller.observe(td, None)
        return controller.z, controller.predicted, find_rag_legs(controller)

    z, legs, refs = adapt([0, 1])
    z_swapped, legs_swapped, refs_swapped = adapt([1, 0])
    assert legs[0] != legs[1]  # the two contexts name different legs
    assert torch.equal(z_swapped, z.flip(0)) and legs_swapped == legs[::-1] and refs_swapped == refs[::-1]


def find_rag_legs(controller) -> list[str]:
    return list(controller.rag.reference_legs)
