"""The meta-SAC loss of eqs. (2)-(7) and (17), composed from TorchRL's ``SACLoss``.

Where TorchRL's defaults differ from the paper, and what this module does:

* Batch split across Q nets. ``SACLoss`` (v1, with a value net) trains each Q net
  on half the batch. The paper regresses both on the whole batch, so
  the Q loss is written here (``qvalue_loss``): the target is computed once and every Q
  net regresses on every sample. (Passing the batch twice,
  ``torch.cat([b, b])``, gives the same loss but evaluates the target V twice: it
  cost 16 % of an update.)
* Loss function. TorchRL defaults to smooth-L1; the paper's eqs. (3) and (5) are
  squared errors: ``loss_function="l2"``. Eq. (3)'s printed ``min`` inside the
  square is read as the usual per-network regression.
* Alpha. TorchRL learns alpha towards a target entropy; the paper names alpha a
  "regularization coefficient" without a value. We keep TorchRL's learned alpha
  (``fixed_alpha=False``) but rescale its usual target, -dim(A) for actions in
  [-1, 1], to the residual's bound b: dim(A) (log b - 1). With b = 0.3 that is
  about 0.03 rad of exploration noise per joint; the unscaled target asks for
  about 0.1 rad, and in our first quick runs the reward per step then fell from
  +0.4 (the RAG alone) to -0.7 and stayed there.
* Target vs online Q in the V target (eq. 5). TorchRL's ``value_loss`` uses the
  target Q params; with ``delay_qvalue=False`` those are the online Q params,
  detached, which is eq. (5). The Q target uses the Polyak-averaged target V
  (eq. 4), updated by ``SoftUpdate``.
* Critic forms (``pipeline/learn/critic_forms.py``). The paper's twin Q with V (SAC v1)
  is the default; without V the loss is TorchRL's SAC v2 (``value_network=None``, target Q
  nets Polyak-averaged), its Q target written here as eq. (4)'s is; the ensemble forms are
  REDQ's critics (``_EnsembleSACLoss``), with V or without.
* Gradient routing. The encoder learns from the critic loss and beta KL (eq. 2):
  the Q loss reads ``z`` with its graph, while the actor and V losses (eqs. 5, 7)
  read ``z`` detached. The recognizer (eq. 17) reads ``z`` detached too, as the
  paper trains it on "the context encoder, which has been previously trained",
  unless ``recognizer_trains_encoder``: then eq. (17)'s gradient also reaches the
  encoder (a deviation; see docs/reproduction.md for why).
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torch.profiler import record_function
from torchrl.objectives import SACLoss, SoftUpdate
from torchrl.objectives.sac import compute_rsample_log_prob
from torchrl.objectives.utils import distance_loss

from modules.context_encoder import kl_to_standard_normal
from pipeline.learn.critic_forms import TWIN, critic_form
from pipeline.world import keys
from pipeline.world.command import DEFAULT_RESIDUAL_BOUND

ACTOR_PARAMS = (keys.LOC, keys.SCALE)
"""The actor's distribution parameters, which the actor loss writes into the tensordict it reads."""


class _PaperSACLoss(SACLoss):
    gamma = 0.99
    reuse_actor_pass = True
    """V's target draws its action from the actor loss's (loc, scale) rather than a second pass."""

    def qvalue_loss(self, tensordict: TensorDictBase):
        # The TD(0) target of eq. (4) by hand: TorchRL's value estimator runs V on s
        # and s' (it is built for advantages), twice the work where only V_target(s') counts.
        nxt = tensordict.get("next")
        with torch.no_grad(), record_function("target_nets"):
            v_next = self._next_value(nxt)
        done = nxt.get(self.tensor_keys.terminated).squeeze(-1)
        target = nxt.get(self.tensor_keys.reward).squeeze(-1) + self.gamma * (~done) * v_next
        td_q = tensordict.select(*self.qvalue_network.in_keys, strict=False)
        td_q = self._vmap_qnetworkN0(td_q, self.qvalue_network_params)  # [num_q, B]: each on all of B
        pred = td_q.get(self.tensor_keys.state_action_value).squeeze(-1)
        loss = distance_loss(pred, target.expand_as(pred), loss_function=self.loss_function).mean()
        return loss, {"td_error": (pred - target).pow(2).detach()}

    def _next_value(self, nxt: TensorDictBase) -> torch.Tensor:
        """The value of s' the Q target bootstraps from: V's target net (with a value net, eq. 4),
        else the soft value of an action the actor draws at s' under the target Q nets (SAC v2:
        the minimum over ``_target_nets`` minus alpha log pi)."""
        if self._version == 1:  # TorchRL's SAC v1: built with a value network
            with self.target_value_network_params.to_module(self.value_network, preserve_module_state=False):
                v_next = self.value_network(nxt.select(*self.value_network.in_keys).copy())
            return v_next.get(self.tensor_keys.value).squeeze(-1)
        in_keys = dict.fromkeys([*self.actor_network.in_keys, *self.qvalue_network.in_keys])
        td = nxt.select(*[k for k in in_keys if k != self.tensor_keys.action], strict=False).copy()
        with self.actor_network_params.to_module(self.actor_network, preserve_module_state=False):
            dist = self.actor_network.get_dist(td)
        action, log_p = compute_rsample_log_prob(dist)
        td.set(self.tensor_keys.action, action)
        td_q = self._vmap_qnetworkN0(td.select(*self.qvalue_network.in_keys), self._target_nets())
        min_q = td_q.get(self.tensor_keys.state_action_value).squeeze(-1).min(0)[0]
        return min_q - self._alpha * log_p

    def value_loss(self, tensordict: TensorDictBase):
        # TorchRL keeps only V's inputs here, but our actor reads its own (noisy)
        # observation, so the actor's inputs are kept too. Otherwise as in TorchRL.
        in_keys = list(dict.fromkeys([*self.value_network.in_keys, *self.actor_network.in_keys]))
        kept = ACTOR_PARAMS if self.reuse_actor_pass else ()
        td = tensordict.select(*in_keys, *kept, strict=False).detach()
        with self.value_network_params.to_module(self.value_network, preserve_module_state=False):
            self.value_network(td)
        pred = td.get(self.tensor_keys.value).squeeze(-1)
        if self.reuse_actor_pass and all(k in td.keys() for k in ACTOR_PARAMS):
            # The actor loss left the actor's (loc, scale) on these inputs in the tensordict, and
            # the target actor is the actor (delay_actor=False): the same numbers as a second
            # actor pass, without its cost. A fresh action is drawn from them, as before.
            dist = self.actor_network[-1].get_dist(td)
        else:
            with self.target_actor_network_params.to_module(self.actor_network, preserve_module_state=False):
                dist = self.actor_network.get_dist(td)
        action, log_p = compute_rsample_log_prob(dist)
        td.set(self.tensor_keys.action, action, inplace=False)
        td = self._vmap_qnetworkN0(td, self._target_nets())
        min_q = td.get(self.tensor_keys.state_action_value).squeeze(-1).min(0)[0]
        target = (min_q - self._alpha * log_p).detach()
        return distance_loss(pred, target, loss_function=self.loss_function).mean(), {}

    def _target_nets(self):
        """The target Q nets whose minimum is the target: both twins (eq. 5; without V, SAC v2's)."""
        return self.target_qvalue_network_params


class _EnsembleSACLoss(_PaperSACLoss):
    """REDQ's critic ensemble (Chen et al. 2021) inside meta-SAC: N Q nets all regress on the
    target, whose minimum is over a random ``sub_sample_len`` of them (fresh each step: V's
    target with a value net, the Q target without one), and the actor maximises their mean.
    Written here rather than with TorchRL's ``REDQLoss``: that loss has no value net and
    evaluates the actor's and the critics' terms on one batch, so z cannot reach the critic loss
    with its graph and the actor's detached (meta-SAC's gradient routing)."""

    sub_sample_len = 2
    subset_generator: torch.Generator | None = None
    """Its own stream for the subsets, so they change while every other draw is held fixed."""
    last_subset: torch.Tensor | None = None
    """The subset of the last target (what the tests read)."""

    def _q_values(self, tensordict: TensorDictBase, params) -> torch.Tensor:
        td = self._vmap_qnetworkN0(tensordict, params)
        return td.get(self.tensor_keys.state_action_value).squeeze(-1)  # [num_q, B]

    def _target_nets(self):
        # Only the subset is evaluated: the other target nets' values were computed and dropped,
        # 8 of 10 forward passes of V's target for nothing (the same values, at 1/5 the cost).
        params = self.target_qvalue_network_params
        subset = torch.randperm(self.num_qvalue_nets, generator=self.subset_generator)[: self.sub_sample_len]
        self.last_subset = subset
        return params[subset]

    def actor_loss(self, tensordict: TensorDictBase):
        with self.actor_network_params.to_module(self.actor_network, preserve_module_state=False):
            dist = self.actor_network.get_dist(tensordict)
        action, log_p = compute_rsample_log_prob(dist)
        td_q = tensordict.select(*self.qvalue_network.in_keys, strict=False)
        td_q.set(self.tensor_keys.action, action)
        mean_q = self._q_values(td_q, self._cached_detached_qvalue_params).mean(0)
        return (self._alpha * log_p - mean_q).mean(), {"log_prob": log_p.detach()}


LOSS_REDUCTIONS = ("mean", "pearl")
"""How the losses over Q nets and tasks are reduced: mean (every term a mean: the twin Q losses
over nets and samples, the KL over tasks) or pearl (PEARL's: the Q nets' batch-mean losses
summed, the KL summed over tasks; with its reward scale 5 the critic pulls on z harder against
the KL term)."""


class MetaSACLoss(nn.Module):
    """All meta-SAC losses for one stacked batch of tasks.

    ``forward(batch [T, B], context [T, C, D], legs [T])`` returns a TensorDict of
    ``loss_qvalue``, ``loss_actor``, ``loss_value`` (the forms with V), ``loss_alpha``, ``loss_kl``
    (beta-weighted), ``loss_recognizer`` and diagnostics; their sum is the
    objective, and each parameter group only receives its own gradients.
    """

    def __init__(self, *, actor, qvalue, value, encoder, recognizer, gamma: float = 0.99,
                 kl_weight: float = 0.1, alpha_init: float = 1.0, fixed_alpha: bool = False,
                 action_dim: int = 12,
                 action_bound: float = DEFAULT_RESIDUAL_BOUND, reward_scale: float = 1.0,
                 recognizer_trains_encoder: bool = False, use_context: bool = True,
                 critic: str = "twin_v", num_qvalue_nets: int = 2, sub_sample_len: int = 2,
                 loss_reductions: str = "mean", vmap_critics: bool = False, reuse_passes: bool = True,
                 extrinsics: nn.Module | None = None):
        """``critic``: a form of ``CRITIC_FORMS`` (``pipeline/learn/critic_forms.py``); the twin
        forms take 2 Q nets, the ensemble forms ``num_qvalue_nets`` with ``sub_sample_len`` of them
        in the target. ``loss_reductions``: one of ``LOSS_REDUCTIONS``. ``vmap_critics``: the Q
        nets in one vmapped call rather than a loop (slower on CPU for 2 nets and for 10:
        ``pipeline.bench update``). ``reuse_passes``: V's target reads the actor loss's (loc,
        scale) and the recognizer's contexts go through the encoder with the tasks' in one pass;
        False runs both passes apart, as the step did before (the same numbers within float
        rounding: the reference of the tests and the bench). ``extrinsics``: the oracle's network
        (``modules.extrinsics``): z of each sample is its output on the sample's true fault vector,
        trained by the critic loss as the encoder is; no context, KL or recognizer."""
        super().__init__()
        self.extrinsics = extrinsics
        self.encoder, self.recognizer = encoder, recognizer
        self.recognizer_trains_encoder = recognizer_trains_encoder
        self.use_context = use_context  # False: plain SAC (z = 0; no encoder, KL or recognizer)
        self.kl_weight, self.reward_scale = kl_weight, reward_scale
        if loss_reductions not in LOSS_REDUCTIONS:
            raise ValueError(f"unknown loss_reductions {loss_reductions!r}; "
                             f"valid: {', '.join(LOSS_REDUCTIONS)}")
        self.pearl_reductions = loss_reductions == "pearl"
        self.form = critic_form(critic)
        if not self.form.ensemble and num_qvalue_nets != TWIN:
            raise ValueError(f"critic {critic} has {TWIN} Q nets, not {num_qvalue_nets}; valid: "
                             f"num_qvalue_nets {TWIN}, or an ensemble form")
        if not 1 <= sub_sample_len <= num_qvalue_nets:
            raise ValueError(f"sub_sample_len {sub_sample_len} is not in 1..{num_qvalue_nets} (the Q nets)")
        loss_class = _EnsembleSACLoss if self.form.ensemble else _PaperSACLoss
        self.sac = loss_class(actor_network=actor, qvalue_network=qvalue,
                              value_network=value if self.form.value_net else None,
                              num_qvalue_nets=num_qvalue_nets, loss_function="l2", alpha_init=alpha_init,
                              fixed_alpha=fixed_alpha,
                              target_entropy=action_dim * (math.log(action_bound) - 1.0),
                              # With V the Q nets have no target of their own (V's target is eq. 4's);
                              # without V the Q target reads Polyak-averaged target Q nets (SAC v2).
                              delay_actor=False, delay_qvalue=not self.form.value_net, delay_value=True,
                              deactivate_vmap=not vmap_critics)
        self.sac.gamma = gamma
        self.sac.reuse_actor_pass = self.reuse_passes = reuse_passes
        if self.form.ensemble:
            self.sac.sub_sample_len = sub_sample_len
            self.sac.subset_generator = torch.Generator().manual_seed(int(torch.randint(2**31, ())))
        _ = self.sac.target_entropy  # registered lazily by TorchRL; now, so checkpoints load strictly

    def target_updater(self, tau: float) -> SoftUpdate:
        return SoftUpdate(self.sac, tau=tau)

    def forward(self, batch: TensorDictBase, context: torch.Tensor, legs: torch.Tensor,
                recognizer_context: torch.Tensor | None = None,
                recognizer_legs: torch.Tensor | None = None,
                recognizer_with_tasks: bool = False) -> TensorDict:
        """``recognizer_context`` [N, C, D] with its labels ``recognizer_legs`` [N]: eq. (17)'s
        cross-entropy reads their z instead of the tasks' (the recipes' ``recognizer_contexts
        adaptation``: contexts collected as Algorithm 2 collects them), or beside the tasks' with
        ``recognizer_with_tasks`` (``recognizer_contexts both``)."""
        tasks, size = batch.shape[:2]
        recognizer_own = recognizer_context is not None and self.use_context
        with record_function("encoder"):
            if self.extrinsics is not None:
                z, kl = None, torch.zeros(())
            elif self.use_context:
                # One encoder pass over both kinds of context: one larger product per layer.
                contexts = [context, recognizer_context] if recognizer_own else [context]
                if self.reuse_passes:
                    (loc, var), *rest = self.encoder.posteriors(contexts)
                else:
                    (loc, var), *rest = [self.encoder(c) for c in contexts]
                z = loc + var.sqrt() * torch.randn_like(loc)  # reparameterised sample, one per task
                kl = kl_to_standard_normal(loc, var).mean()
            else:
                z, kl = torch.zeros(tasks, self.encoder.latent_dim), torch.zeros(())
            if z is not None:
                z_rows = z[:, None, :].expand(tasks, size, z.shape[-1]).reshape(tasks * size, -1)

        flat = batch.reshape(-1).clone(False)
        if self.extrinsics is not None:  # the oracle: z of each sample from its true fault
            z_rows = self.extrinsics(flat.get(keys.FAULT_VECTOR))
            with torch.no_grad():
                z_next = self.extrinsics(flat.get((keys.NEXT, keys.FAULT_VECTOR)))
            z = torch.zeros(tasks, z_rows.shape[-1])  # the recognizer's input: it has no leg to learn
        else:
            z_next = z_rows.detach()
        reward = flat.get((keys.NEXT, keys.REWARD)) * self.reward_scale
        flat.set((keys.NEXT, keys.REWARD), reward)
        detached = flat.clone(False)
        for td, value in ((flat, z_rows), (detached, z_rows.detach())):
            td.set(keys.Z, value)
            td.set((keys.NEXT, keys.Z), z_next)

        with record_function("critics"):
            loss_q, _ = self.sac.qvalue_loss(flat)
        loss_kl = self.kl_weight * kl
        if self.pearl_reductions:  # PEARL's sums: over the Q nets' losses and over the tasks' KL
            loss_q, loss_kl = loss_q * self.sac.num_qvalue_nets, loss_kl * tasks
        with record_function("actor"):
            loss_actor, meta = self.sac.actor_loss(detached)
            loss_alpha = self.sac.alpha_loss(meta["log_prob"]).mean()
        if self.form.value_net:
            with record_function("value"):
                loss_value, _ = self.sac.value_loss(detached)
        with record_function("recognizer"):
            if recognizer_own:
                r_loc, r_var = rest[0]
                z_recog = r_loc + r_var.sqrt() * torch.randn_like(r_loc)
                if recognizer_with_tasks:
                    z_recog, legs = torch.cat([z, z_recog]), torch.cat([legs, recognizer_legs])
                else:
                    legs = recognizer_legs
            else:
                z_recog = z
            logits = self.recognizer(z_recog if self.recognizer_trains_encoder else z_recog.detach())
            trains_recognizer = self.use_context and self.extrinsics is None  # the oracle knows the leg
            loss_recog = nn.functional.cross_entropy(logits, legs) if trains_recognizer else torch.zeros(())
        out = TensorDict({
            "loss_qvalue": loss_q, "loss_actor": loss_actor,
            "loss_alpha": loss_alpha, "loss_kl": loss_kl, "loss_recognizer": loss_recog,
            "kl": kl.detach(), "alpha": self.sac._alpha.detach(),
            "entropy": -meta["log_prob"].mean().detach(),
            "recognizer_accuracy": (logits.argmax(-1) == legs).float().mean(),
        }, batch_size=[])
        if self.form.value_net:  # without V there is no eq. (5)
            out["loss_value"] = loss_value
        return out


LOSS_KEYS = ("loss_qvalue", "loss_actor", "loss_value", "loss_alpha", "loss_kl", "loss_recognizer")


def total_loss(losses: TensorDict, *, actor: bool = True) -> torch.Tensor:
    """The objective (the loss terms present); ``actor=False`` leaves the actor and alpha
    out (critic warm-up)."""
    skip = () if actor else ("loss_actor", "loss_alpha")
    return sum(losses[k] for k in LOSS_KEYS if k not in skip and k in losses.keys())
