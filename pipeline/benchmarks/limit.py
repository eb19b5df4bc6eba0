"""The update step against this machine's limit: ``python -m pipeline.bench update``'s settings.

For each setting of the quick preset's gradient step (``SETTINGS``: precision, the passes the
step shares, learner threads) the bench measures, in one run:

* the step's wall time (interleaved rounds, best kept) and its matrix-product FLOPs;
* the **GEMM peak** at the step's own products: every ``mm``/``addmm``/``bmm`` the step issues
  (forward and backward, its shapes and strides, recorded once) is replayed alone at the
  setting's thread count, in float32 and in bf16, and the peak is the replay's FLOPs over its
  time. ``efficiency`` is the step's FLOPs over its wall time, over the peak of its own
  precision: 1 would be a step that does nothing but its products, at their best rate;
* a **per-part breakdown** from ``torch.profiler``: the loss labels its parts
  (``record_function``: encoder, critics, target nets, actor, V, recognizer, optimizer) and each
  backward op is charged to the part whose forward op made it (the autograd sequence number).
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass

import torch
from tensordict import TensorDict
from torch.profiler import ProfilerActivity, profile
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils.flop_counter import flop_registry

from pipeline.benchmarks.timing import interleaved_rounds
from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.buffers import transition_dim
from pipeline.learn.critic_forms import DEFAULT_CRITIC
from pipeline.learn.meta_sac import MetaSACLoss
from pipeline.learn.update import make_optimizer, make_update_step
from pipeline.world import keys

PARTS = ("encoder", "critics", "target_nets", "actor", "value", "recognizer", "optimizer")
"""The loss's ``record_function`` labels; what none of them covers is ``rest``."""

QUICK = AgentConfig(actor_hidden=(256, 256), critic_hidden=(256, 256), encoder_inputs="normalized_delta")
"""The quick preset's networks (recipes/meta_sac.py)."""


@dataclass(frozen=True)
class Setting:
    precision: str
    reuse_passes: bool
    threads: int
    critic: str = DEFAULT_CRITIC
    """The loss's critic form (``pipeline/learn/critic_forms.py``)."""


SETTINGS = {
    "before": Setting("fp32", False, 1, "twin_v"),
    "bf16_twin_v": Setting("bf16", True, 1, "twin_v"),
    "fp32": Setting("fp32", True, 1),
    "bf16": Setting("bf16", True, 1),
    "fp32_2threads": Setting("fp32", True, 2),
    "bf16_2threads": Setting("bf16", True, 2),
}
"""``before``: the step as ``make train`` ran it before this work (float32, every pass apart,
the one learner thread beside the collection worker, the paper's critic with V). ``bf16_twin_v``:
the bf16 step with that critic (the default before the critic study). The others are at the
recipes' default critic; the learner has 1 thread while the worker collects and 2 while it
waits (``pipeline.learn.threads``)."""

GEMMS = ("mm", "addmm", "bmm")
BACKWARD_FUNCTION = 1
"""The profiler's scope of an autograd node's backward (torch's RecordScope.BACKWARD_FUNCTION)."""


def quick_batch(*, tasks: int = 4, batch: int = 128, context: int = 64, recognizer_per_task: int = 8,
                adapt_steps: int = 50, seed: int = 0):
    """Random data of the quick preset's step: [tasks, batch] transitions, [tasks, context]
    contexts, and eq. (17)'s adaptation contexts (``recognizer_contexts both``)."""
    g = torch.Generator().manual_seed(seed)

    def r(*s):
        return torch.randn(*s, generator=g)

    td = TensorDict({keys.OBSERVATION: r(tasks, batch, keys.STATE_DIM),
                     keys.OBSERVATION_ACTOR: r(tasks, batch, keys.STATE_DIM),
                     keys.ACTION: 0.15 * torch.tanh(r(tasks, batch, 12)),
                     keys.NEXT: {keys.OBSERVATION: r(tasks, batch, keys.STATE_DIM),
                                 keys.OBSERVATION_ACTOR: r(tasks, batch, keys.STATE_DIM),
                                 keys.REWARD: r(tasks, batch, 1),
                                 keys.DONE: torch.zeros(tasks, batch, 1, dtype=torch.bool),
                                 keys.TERMINATED: torch.zeros(tasks, batch, 1, dtype=torch.bool)}},
                    [tasks, batch])
    legs = torch.arange(tasks) % 4
    extra = {"recognizer_context": r(tasks * recognizer_per_task, adapt_steps * 3 // 4, transition_dim()),
             "recognizer_legs": legs.repeat_interleave(recognizer_per_task), "recognizer_with_tasks": True}
    return td, r(tasks, context, transition_dim()), legs, extra


def make_step(setting: Setting, config: AgentConfig = QUICK, seed: int = 0, *, use_context: bool = True,
              **critic):
    """The recipe's step (fused Adam, quick networks, the encoder trained by eq. 17) in ``setting``;
    ``critic``: the loss's critic form (``critic``, ``num_qvalue_nets``, ``sub_sample_len``);
    without the context (Ref+PartSAC) there is no encoder pass, no recognizer and no eq. (17)."""
    torch.manual_seed(seed)
    agent = Agent(config)
    loss = MetaSACLoss(actor=agent.actor, qvalue=agent.qvalue, value=agent.value, encoder=agent.encoder,
                       recognizer=agent.recognizer, kl_weight=0.01, alpha_init=1e-3,
                       recognizer_trains_encoder=True, reuse_passes=setting.reuse_passes,
                       use_context=use_context, **{"critic": setting.critic, **critic})
    optimizer = make_optimizer(loss, agent.actor, lr=3e-4, actor_lr=1e-4, adam="fused")
    step = make_update_step(loss, optimizer, loss.target_updater(5e-3), precision=setting.precision)
    td, context, legs, extra = quick_batch()
    extra = extra if use_context else {}
    return lambda: step(td, context, legs, **extra)


class _Gemms(TorchDispatchMode):
    """Records every matrix product of a call: (op, shapes, strides, dtype), and its FLOPs."""

    def __init__(self):
        super().__init__()
        self.calls: list[tuple] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        out = func(*args, **(kwargs or {}))
        name = func._overloadpacket.__name__
        if name in GEMMS:
            tensors = [a for a in args if isinstance(a, torch.Tensor)]
            flops = flop_registry[func._overloadpacket](*[t.shape for t in tensors], out_val=out.shape)
            self.calls.append((func, tuple((tuple(t.shape), tuple(t.stride())) for t in tensors),
                               tensors[-1].dtype, flops))
        return out


def step_gemms(step) -> list[tuple]:
    with _Gemms() as recorder:
        step()
    return recorder.calls


def gemm_peak(calls: list[tuple], dtype: torch.dtype, *, reps: int = 20, rounds: int = 3) -> float:
    """GFLOP/s of the recorded products replayed alone in ``dtype`` (best of ``rounds``)."""
    inputs = []
    for func, layouts, _, flops in calls:
        tensors = [torch.empty_strided(shape, stride, dtype=dtype).normal_() for shape, stride in layouts]
        inputs.append((func, tensors, flops))
    total = sum(f for _, _, f in inputs)
    best = float("inf")
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(reps):
            for func, tensors, _ in inputs:
                func(*tensors)
        best = min(best, (time.perf_counter() - start) / reps)
    return total / best / 1e9


def _label(event, seq_parts: dict[int, str]) -> str | None:
    """The part an event belongs to: its own label, its ancestor's, or its forward op's."""
    node = event
    while node is not None:
        if node.name in PARTS:
            return node.name
        if node.scope == BACKWARD_FUNCTION and node.sequence_nr in seq_parts:
            return seq_parts[node.sequence_nr]
        node = node.cpu_parent
    return None


def part_breakdown(step, *, steps: int = 5) -> dict[str, float]:
    """Milliseconds per step of each part (``PARTS`` and ``rest``), from ``torch.profiler``."""
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(steps):
            step()
    events = prof.events()
    seq_parts: dict[int, str] = {}
    for ev in events:  # forward ops: the sequence number autograd gives the node they make
        if ev.sequence_nr >= 0 and ev.scope != BACKWARD_FUNCTION:
            part = _label(ev, {})
            if part is not None:
                seq_parts.setdefault(ev.sequence_nr, part)
    totals: dict[str, float] = defaultdict(float)
    for ev in events:
        if ev.name in PARTS:
            continue  # a label's own time is its children's
        totals[_label(ev, seq_parts) or "rest"] += ev.self_cpu_time_total / 1e3 / steps
    return {part: round(totals.get(part, 0.0), 2) for part in (*PARTS, "rest")}


def bench_settings(settings: dict[str, Setting] = SETTINGS, *, steps: int = 10, rounds: int = 5,
                   config: AgentConfig = QUICK, gemm_reps: int = 20, profiled_steps: int = 5) -> dict:
    """Every setting's step time, FLOPs, GEMM peaks, efficiency and parts, interleaved."""
    default_threads = torch.get_num_threads()
    steps_by_name = {name: make_step(s, config) for name, s in settings.items()}
    out: dict[str, dict] = {}
    for name, fn in steps_by_name.items():
        torch.set_num_threads(settings[name].threads)
        for _ in range(3):
            fn()  # warm-up
        calls = step_gemms(fn)
        out[name] = {"precision": settings[name].precision, "reuse_passes": settings[name].reuse_passes,
                     "critic": settings[name].critic,
                     "threads": settings[name].threads, "gflop": sum(c[3] for c in calls) / 1e9,
                     "gemm_calls": len(calls),
                     "peak_gflops": {"fp32": gemm_peak(calls, torch.float32, reps=gemm_reps),
                                     "bf16": gemm_peak(calls, torch.bfloat16, reps=gemm_reps)}}
    times = interleaved_rounds(steps_by_name, rounds=rounds, steps=steps,
                               before=lambda name: torch.set_num_threads(settings[name].threads))
    for name, fn in steps_by_name.items():
        torch.set_num_threads(settings[name].threads)
        row = out[name]
        row["step_ms"] = 1e3 * min(times[name])
        row["all_ms"] = [round(1e3 * t, 2) for t in times[name]]
        row["achieved_gflops"] = row["gflop"] / (row["step_ms"] / 1e3)
        row["efficiency"] = row["achieved_gflops"] / row["peak_gflops"][row["precision"]]
        row["parts_ms"] = part_breakdown(fn, steps=profiled_steps)
    torch.set_num_threads(default_threads)
    reference = out["before"]["step_ms"] if "before" in out else None
    for row in out.values():
        row["speedup_vs_before"] = reference / row["step_ms"] if reference else None
    return {"settings": out, "steps_per_round": steps, "rounds": rounds}


def report(result: dict) -> str:
    lines = ["quick-preset gradient step (4 tasks x batch 128, context 64, 32 adaptation contexts), "
             "best of interleaved rounds:"]
    for name, r in result["settings"].items():
        peak = r["peak_gflops"]
        lines.append(f"  {name:>14}: {r['step_ms']:6.1f} ms  {r['gflop']:.2f} GFLOP -> "
                     f"{r['achieved_gflops']:5.1f} GFLOP/s; GEMM peak at its shapes fp32 "
                     f"{peak['fp32']:.0f} / bf16 {peak['bf16']:.0f} GFLOP/s; efficiency "
                     f"{r['efficiency']:.2f} of {r['precision']}'s; {r['speedup_vs_before']:.2f}x of before")
        parts = ", ".join(f"{k} {v:.1f}" for k, v in r["parts_ms"].items())
        lines.append(f"  {'':>14}  parts (ms/step): {parts}")
    return "\n".join(lines)
