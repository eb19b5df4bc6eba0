"""``python -m pipeline.bench critics``: every critic form's step, with and without the encoder."""

import json

from pipeline.bench import main
from pipeline.learn.critic_forms import CRITIC_FORMS


def test_bench_critics_times_every_form_against_the_papers(tmp_path, capsys):
    out = tmp_path / "critics.json"
    assert main(["critics", "--steps", "1", "--rounds", "1", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    arms = {(r["critic"], r["use_context"]): r for r in result["rows"]}
    assert set(arms) == {(c, e) for c in CRITIC_FORMS for e in (True, False)}
    assert all(r["ms"] > 0 for r in arms.values())
    assert arms[("twin_v", True)]["vs_twin_v"] == 1.0 and arms[("ensemble", False)]["q_nets"] == 10
    assert "ensemble_v" in capsys.readouterr().out
