"""The update benchmark's two sides compute the same kind of step; no timing is asserted."""

import pytest
import torch

from pipeline.benchmarks.update import PlainMetaSAC, _data, bench_update
from pipeline.learn.agent import AgentConfig

SMALL = AgentConfig(encoder_hidden=(16,), recognizer_hidden=(16,), actor_hidden=(16,), critic_hidden=(16,))


def test_bench_update_reports_each_sides_best_round():
    result = bench_update(tasks=2, batch=8, context=4, steps=2, rounds=2, config=SMALL, compile=False)
    sides = {"plain", "project", "project_fused_adam", "project_meta_redq", "project_meta_redq_vmap"}
    assert set(result["all_s"]) == sides
    for side, rounds in result["all_s"].items():  # every side timed the same rounds of the same steps
        assert len(rounds) == 2 and all(t > 0 for t in rounds), side
        assert result[f"{side}_ms"] == pytest.approx(1e3 * min(rounds)), side  # its best round
    assert result["ratio"] == pytest.approx(min(result["all_s"]["project"]) / min(result["all_s"]["plain"]))
    # the work each step does: ten critics do more than two, and vmapping them does the same work
    flops = result["gflops"]
    assert result["project_meta_redq_flops_vs_project"] > 1.5
    assert flops["project_meta_redq_vmap"] == pytest.approx(flops["project_meta_redq"], rel=0.02)
    assert flops["project_fused_adam"] == pytest.approx(flops["project"], rel=1e-6)


def test_plain_step_trains_every_network():
    torch.manual_seed(0)
    plain = PlainMetaSAC(SMALL)
    raw, _, ctx, legs = _data(2, 8, 4)
    loss = plain.loss(raw, ctx, legs)
    loss.backward()
    for net in (plain.encoder, plain.recognizer, plain.actor, plain.q1, plain.q2, plain.v):
        assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in net.parameters())
    assert all(p.grad is None for p in plain.v_target.parameters())
    with torch.no_grad():  # V moves (as after an optimizer step); its target follows by tau
        for p in plain.v.parameters():
            p.add_(1.0)
    before = [p.clone() for p in plain.v_target.parameters()]
    plain.polyak()
    assert any(not torch.equal(a, b) for a, b in zip(before, plain.v_target.parameters()))


@pytest.mark.slow
@pytest.mark.parametrize("collector", ["sync", "multiprocess"])
def test_bench_loop_case_runs_the_recipe_as_its_own_process(collector):
    from pipeline.benchmarks.loop import run_case

    row = run_case(collector, 1, 1)  # one quick-preset round, updates on
    assert row["frames"] == 400 and row["updates"] == 40
    assert row["frames_per_s"] > 0 and row["wall_s"]["train"] >= row["wall_s"]["update"] > 0


@pytest.mark.slow
def test_bench_update_reports_eager_and_compiled_side_by_side():
    result = bench_update(tasks=2, batch=8, context=4, steps=1, rounds=1, config=SMALL, compile=True)
    assert set(result["all_s"]) >= {"project_fused_adam", "project_compiled"}
    for name in ("project_fused_adam", "project_compiled"):
        assert result[f"{name}_ms"] == pytest.approx(1e3 * min(result["all_s"][name]))
    # The compiled side's warm-up holds torch.compile's tracing: far longer than an eager warm-up.
    assert result["warmup_s"]["project_compiled"] > 10 * result["warmup_s"]["project_fused_adam"]


def test_bench_settings_reports_peak_efficiency_and_parts_for_each_setting():
    from pipeline.benchmarks.limit import PARTS, SETTINGS, bench_settings

    result = bench_settings(steps=1, rounds=1, config=SMALL, gemm_reps=1, profiled_steps=1)
    assert set(result["settings"]) == set(SETTINGS)
    for name, row in result["settings"].items():
        assert row["gflop"] > 0 and row["gemm_calls"] > 20, name
        assert row["peak_gflops"]["fp32"] > 0 and row["peak_gflops"]["bf16"] > 0, name
        assert row["achieved_gflops"] > 0 and row["efficiency"] > 0, name
        assert set(row["parts_ms"]) == {*PARTS, "rest"}, name
        # every labelled part of the step ran, backward included, so each has time charged to it
        with_v = ("value",) if row["critic"] == "twin_v" else ()
        labelled = ("encoder", "critics", "actor", "optimizer", *with_v)
        assert all(row["parts_ms"][p] > 0 for p in labelled), name
    assert result["settings"]["bf16"]["parts_ms"]["value"] == 0  # the default critic has no V
    flops = {name: row["gflop"] for name, row in result["settings"].items()}
    # sharing the actor's pass saves its products; the precision and threads change no work
    assert flops["fp32"] < flops["bf16_twin_v"] < flops["before"]  # no V; then the shared actor pass
    assert flops["bf16"] == pytest.approx(flops["fp32"]) == pytest.approx(flops["bf16_2threads"])
    assert result["settings"]["before"]["speedup_vs_before"] == pytest.approx(1.0)
