"""``python -m pipeline.bench update``: one meta-SAC gradient step, project vs plain torch.

Both sides do the same arithmetic on the same data: context encoder -> z (product of
Gaussians, reparameterised), KL, twin Q on the full batch against the target V, the
actor loss with Q held fixed, the V loss of eq. (5), the alpha and recognizer losses,
one backward, one Adam step and the Polyak update of V. The plain side is written
directly with ``nn.Sequential`` and tensors; the project side is ``MetaSACLoss`` over
the TensorDict modules. Rounds are interleaved and each side's best is kept.
"""

from __future__ import annotations

import copy
import math
import time

import torch
from tensordict import TensorDict
from torch import nn
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils._pytree import tree_map
from torch.utils.flop_counter import flop_registry

from pipeline.benchmarks.timing import interleaved_rounds
from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.buffers import transition_dim
from pipeline.learn.meta_sac import MetaSACLoss
from pipeline.learn.update import make_optimizer, make_update_step


def _mlp(sizes: list[int]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers[:-1])


class PlainMetaSAC(nn.Module):
    """The same networks and losses as ``MetaSACLoss``, in plain torch."""

    def __init__(self, config: AgentConfig, obs: int = 37, act: int = 12, gamma: float = 0.99,
                 kl_weight: float = 0.1, tau: float = 5e-3):
        super().__init__()
        z, self.z_dim, self.act, self.bound = config.latent_dim, config.latent_dim, act, config.residual_bound
        self.gamma, self.kl_weight, self.tau = gamma, kl_weight, tau
        self.encoder = _mlp([transition_dim(obs, act), *config.encoder_hidden, 2 * z])
        self.recognizer = _mlp([z, *config.recognizer_hidden, 4])
        self.actor = _mlp([obs + z, *config.actor_hidden, 2 * act])
        self.q1 = _mlp([obs + act + z, *config.critic_hidden, 1])
        self.q2 = _mlp([obs + act + z, *config.critic_hidden, 1])
        self.v = _mlp([obs + z, *config.critic_hidden, 1])
        self.v_target = copy.deepcopy(self.v).requires_grad_(False)
        self.log_alpha = nn.Parameter(torch.tensor(0.0))

    def _policy(self, obs, z):
        loc, raw = self.actor(torch.cat([obs, z], -1)).chunk(2, -1)
        scale = nn.functional.softplus(raw) + 1e-4
        u = loc + scale * torch.randn_like(loc)
        a = torch.tanh(u)
        log_p = (-0.5 * ((u - loc) / scale) ** 2 - scale.log() - 0.5 * math.log(2 * math.pi)).sum(-1)
        log_p = log_p - (torch.log(self.bound * (1 - a.pow(2)) + 1e-6)).sum(-1)
        return self.bound * a, log_p

    def _q(self, params_detached: bool, obs, a, z):
        x = torch.cat([obs, a, z], -1)
        if not params_detached:
            return self.q1(x), self.q2(x)
        outs = []
        for net in (self.q1, self.q2):
            p = {k: v.detach() for k, v in net.named_parameters()}
            outs.append(torch.func.functional_call(net, p, (x,)))
        return outs

    def loss(self, b: dict, context: torch.Tensor, legs: torch.Tensor) -> torch.Tensor:
        t, n = b["obs"].shape[:2]
        loc, raw = self.encoder(context).chunk(2, -1)
        var = nn.functional.softplus(raw).clamp_min(1e-7)
        post_var = 1.0 / (1.0 / var).sum(-2)
        post_loc = post_var * (loc / var).sum(-2)
        z = post_loc + post_var.sqrt() * torch.randn_like(post_loc)
        kl = 0.5 * (post_var + post_loc.pow(2) - 1 - post_var.log()).sum(-1).mean()
        zr = z[:, None].expand(t, n, self.z_dim).reshape(t * n, -1)
        zd = zr.detach()
        flat = {k: v.reshape(t * n, -1) for k, v in b.items()}
        alpha = self.log_alpha.exp().detach()
        with torch.no_grad():
            target = flat["rew"] + self.gamma * (1 - flat["term"]) * self.v_target(
                torch.cat([flat["next_obs"], zd], -1))
        q1, q2 = self._q(False, flat["obs"], flat["act"], zr)
        loss_q = 0.5 * ((q1 - target).pow(2).mean() + (q2 - target).pow(2).mean())
        a, log_p = self._policy(flat["obs_actor"], zd)
        q1a, q2a = self._q(True, flat["obs"], a, zd)
        loss_pi = (alpha * log_p - torch.min(q1a, q2a).squeeze(-1)).mean()
        loss_alpha = -(self.log_alpha * (log_p.detach() - self.act)).mean()
        with torch.no_grad():
            a2, log_p2 = self._policy(flat["obs_actor"], zd)
            q1b, q2b = self._q(True, flat["obs"], a2, zd)
            v_target = torch.min(q1b, q2b).squeeze(-1) - alpha * log_p2
        loss_v = (self.v(torch.cat([flat["obs"], zd], -1)).squeeze(-1) - v_target).pow(2).mean()
        loss_rec = nn.functional.cross_entropy(self.recognizer(z.detach()), legs)
        return loss_q + loss_pi + loss_alpha + loss_v + self.kl_weight * kl + loss_rec

    @torch.no_grad()
    def polyak(self) -> None:
        for p, tp in zip(self.v.parameters(), self.v_target.parameters()):
            tp.lerp_(p, self.tau)


def _data(tasks: int, batch: int, context: int):
    g = torch.Generator().manual_seed(0)

    def r(*s):
        return torch.randn(*s, generator=g)

    raw = {"obs": r(tasks, batch, 37), "obs_actor": r(tasks, batch, 37),
           "act": (0.3 * torch.tanh(r(tasks, batch, 12))), "rew": r(tasks, batch, 1),
           "next_obs": r(tasks, batch, 37), "next_obs_actor": r(tasks, batch, 37),
           "term": torch.zeros(tasks, batch, 1)}
    td = TensorDict({"observation": raw["obs"], "observation_actor": raw["obs_actor"], "action": raw["act"],
                     "next": {"observation": raw["next_obs"], "observation_actor": raw["next_obs_actor"],
                              "reward": raw["rew"], "done": raw["term"].bool(),
                              "terminated": raw["term"].bool()}}, [tasks, batch])
    return raw, td, r(tasks, context, transition_dim()), torch.arange(tasks) % 4


def bench_update(*, tasks: int = 4, batch: int = 256, context: int = 64, steps: int = 20, rounds: int = 3,
                 config: AgentConfig = AgentConfig(), compile: bool = True) -> dict:
    """Interleaved rounds of: plain torch; the project's step with torch's default Adam, with
    fused Adam, Ref+MetaREDQ's step (10 critics, default Adam), and (``compile``) with fused
    Adam and ``torch.compile``d objective. Each keeps
    its best round; the compile time is the first calls' wall time, reported apart."""
    torch.manual_seed(0)
    raw, td, ctx, legs = _data(tasks, batch, context)

    def project_step(adam: str, compiled: bool, **ensemble):
        agent = Agent(config)
        loss = MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                           recognizer=agent.recognizer, **ensemble)
        optimizer = make_optimizer(loss, agent.actor, lr=3e-4, actor_lr=3e-4, adam=adam)
        step = make_update_step(loss, optimizer, loss.target_updater(5e-3), compile=compiled)
        return lambda: step(td, ctx, legs)

    plain = PlainMetaSAC(config)
    opt_plain = torch.optim.Adam([p for p in plain.parameters() if p.requires_grad], lr=3e-4)

    def plain_step():
        loss = plain.loss(raw, ctx, legs)
        opt_plain.zero_grad()
        loss.backward()
        opt_plain.step()
        plain.polyak()

    sides = {"plain": plain_step, "project": project_step("default", False),
             "project_fused_adam": project_step("fused", False),
             # Ref+MetaREDQ's step (recipes/meta_redq.py): 10 critics, V's target over a random 2.
             "project_meta_redq": project_step("default", False, critic="ensemble_v", num_qvalue_nets=10),
             # The same with the ten Q nets in one vmapped call (TorchRL's functional ensemble).
             "project_meta_redq_vmap": project_step("default", False, critic="ensemble_v", num_qvalue_nets=10,
                                                    vmap_critics=True)}
    if compile:
        sides["project_compiled"] = project_step("fused", True)
    warmup_s = {}
    for name, fn in sides.items():
        start = time.perf_counter()
        for _ in range(3):
            fn()  # warm-up (and compilation)
        warmup_s[name] = time.perf_counter() - start
    flops = {name: _flops(fn) for name, fn in sides.items() if name != "project_compiled"}
    times = interleaved_rounds(sides, rounds=rounds, steps=steps)
    best = {k: min(v) for k, v in times.items()}
    out = {"tasks": tasks, "batch_size": batch, "context_batch_size": context, "steps_per_round": steps,
           "rounds": rounds, "torch_threads": torch.get_num_threads(), "all_s": times,
           "warmup_s": warmup_s, "ratio": best["project"] / best["plain"]}
    out.update({f"{k}_ms": 1e3 * v for k, v in best.items()})
    out["gflops"] = {k: v / 1e9 for k, v in flops.items()}
    for name in sides:
        if name.startswith("project_"):
            out[f"{name}_vs_project"] = best[name] / best["project"]
            if name in flops:
                out[f"{name}_flops_vs_project"] = flops[name] / flops["project"]
    return out


class _MatmulFlops(TorchDispatchMode):
    """Counts the FLOPs of every matrix product (forward and backward) by torch's own formulas
    (``torch.utils.flop_counter.flop_registry``). Written here because ``FlopCounterMode``'s
    module tracker tests TensorDict modules for truth, which tensordict refuses."""

    def __init__(self):
        super().__init__()
        self.flops = 0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        out = func(*args, **(kwargs or {}))
        formula = flop_registry.get(func._overloadpacket)
        if formula is not None:
            shapes = tree_map(lambda x: x.shape if isinstance(x, torch.Tensor) else x,
                              (args, kwargs or {}, out))
            self.flops += formula(*shapes[0], **shapes[1], out_val=shapes[2])
        return out


def _flops(step) -> float:
    """The floating-point operations of the matrix products of one call of ``step``: a lower
    bound on the time ratio of two steps on a machine those products keep busy, whatever the
    batching (the ensemble issue's vmap changes the calls, not the work)."""
    with _MatmulFlops() as counter:
        step()
    return float(counter.flops)
