"""The gradient step of each critic form: ``python -m pipeline.bench critics``.

The quick preset's step at the recipes' defaults (bf16, the shared passes, one learner thread,
fused Adam; ``pipeline.benchmarks.limit.make_step``) in every form of
``pipeline/learn/critic_forms.py``, with the encoder (Ref+MetaRL: eq. 17's contexts too) and
without it (Ref+PartSAC: z = 0, no recognizer), the ensembles at ``num_critics`` Q nets.
Interleaved rounds, each arm's best kept: what the critic study's wall times per run are made of.
"""

from __future__ import annotations

import torch

from pipeline.benchmarks.limit import SETTINGS, make_step
from pipeline.benchmarks.timing import interleaved_rounds
from pipeline.learn.critic_forms import CRITIC_FORMS, critic_nets

ENCODER = {True: "with the encoder", False: "no encoder"}


def bench_critics(*, steps: int = 10, rounds: int = 5, num_critics: int = 10, critic_subset: int = 2,
                  setting: str = "bf16") -> dict:
    """Milliseconds per step for each (form, encoder) arm, and each against the paper's twin_v."""
    torch.set_num_threads(SETTINGS[setting].threads)
    arms = {}
    for name in CRITIC_FORMS:
        nets, subset = critic_nets(name, num_critics, critic_subset)
        for use_context in (True, False):
            arms[(name, use_context)] = make_step(SETTINGS[setting], use_context=use_context, critic=name,
                                                  num_qvalue_nets=nets, sub_sample_len=subset)
    for fn in arms.values():
        for _ in range(3):
            fn()  # warm-up
    times = interleaved_rounds(arms, rounds=rounds, steps=steps)
    rows = []
    for (name, use_context), ts in times.items():
        ms = 1e3 * min(ts)
        paper = 1e3 * min(times[("twin_v", use_context)])
        rows.append({"critic": name, "use_context": use_context, "q_nets": critic_nets(name, num_critics,
                     critic_subset)[0], "ms": round(ms, 2), "vs_twin_v": round(ms / paper, 3)})
    return {"setting": setting, "threads": SETTINGS[setting].threads, "steps": steps, "rounds": rounds,
            "num_critics": num_critics, "critic_subset": critic_subset, "rows": rows}


def report(result: dict) -> str:
    lines = [f"gradient step per critic form, quick preset ({result['setting']}, {result['threads']} "
             f"thread(s), best of {result['rounds']} rounds x {result['steps']} steps)",
             f"{'critic':11} {'Q nets':>6} {'encoder':>18} {'ms':>7} {'vs twin_v':>9}"]
    for r in result["rows"]:
        lines.append(f"{r['critic']:11} {r['q_nets']:>6} {ENCODER[r['use_context']]:>18} {r['ms']:7.1f} "
                     f"{r['vs_twin_v']:9.2f}")
    return "\n".join(lines)
