"""The inference benchmark runs both runtimes on the same step; no timing is asserted."""

import pytest

from pipeline.bench import main
from pipeline.benchmarks.inference import bench_inference, report


@pytest.mark.slow  # 16 s: it times the MPC and DT steps too
def test_bench_inference_reports_every_case():
    result = bench_inference(calls=3, rounds=1, context_steps=5)
    for case in ("rag_only", "onnx_step", "torch_step", "onnx_adapt", "torch_adapt"):
        assert result[case]["calls"] == 3 and result[case]["median_ms"] > 0
    assert result["speedup_vs_paper"] == pytest.approx(0.6 / result["onnx_step"]["median_ms"])
    assert "RAG + onnxruntime actor" in report(result)


def test_bench_inference_rejects_unknown_networks(capsys):
    assert main(["inference", "--networks", "huge"]) == 2
    assert "valid choices: quick, paper" in capsys.readouterr().err
