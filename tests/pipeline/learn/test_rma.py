"""Ref+RMA's phase 2: the student keeps the teacher's policy and learns its latent from contexts."""

import pytest
import torch

from pipeline.learn.agent import Agent, AgentConfig
from pipeline.learn.buffers import transition_dim
from pipeline.learn.rma import FROZEN, StudentData, student_from_teacher, teacher_latents, train_student
from pipeline.world import keys
from pipeline.world.faults import fault_vector_dim, parse_stuck
from pipeline.world.robots import LEGS
from tests.conftest import run_cli, untrained_run
from tests.pipeline.learn.test_meta_sac import SMALL

STUDENT = AgentConfig(**{**SMALL.__dict__, "encoder_inputs": "normalized_delta"})
FAULTS = [parse_stuck([s]) for s in ("FL_knee=1.2", "FL_hip=-0.4", "FR_knee=2.0", "FR_hip=0.3")]


def _pair(seed: int = 0) -> tuple[Agent, Agent]:
    torch.manual_seed(seed)
    teacher = Agent(AgentConfig(**{**SMALL.__dict__, "latent_source": "oracle"}))
    with torch.no_grad():  # a trained teacher's latents differ by about 1 between faults; fresh ones barely
        for p in teacher.extrinsics.parameters():
            p.mul_(3)
    student = Agent(STUDENT, obs_dim=keys.STATE_DIM)
    return teacher, student_from_teacher(teacher, student)


def _data(per_fault: int, seed: int) -> StudentData:
    """Contexts whose transitions carry their fault (the stuck joint's value in one feature per
    joint, plus noise), as a stuck joint's angle shows in the real ones."""
    g = torch.Generator().manual_seed(seed)
    contexts, vectors, legs = [], [], []
    for fault in FAULTS:
        vector = torch.from_numpy(fault.vector()).float()
        ctx = 0.3 * torch.randn(per_fault, 6, transition_dim(keys.STATE_DIM, 12), generator=g)
        ctx[..., :12] += 3 * vector.reshape(12, -1)[:, -1]  # each joint's stuck value
        contexts.append(ctx)
        vectors.append(vector.expand(per_fault, -1))
        legs += [LEGS.index(fault.injured_legs[0])] * per_fault
    return StudentData(torch.cat(contexts), torch.cat(vectors), torch.tensor(legs))


def test_the_student_takes_the_teachers_policy_frozen_and_not_its_fault_input():
    teacher, student = _pair()
    assert student.extrinsics is None
    for name in FROZEN:
        for a, b in zip(getattr(teacher, name).parameters(), getattr(student, name).parameters()):
            assert torch.equal(a, b) and not b.requires_grad
    with pytest.raises(ValueError, match="not a Ref\\+Oracle agent"):
        student_from_teacher(Agent(SMALL), Agent(STUDENT))


def test_the_students_regression_loss_falls_on_a_tiny_dataset_and_its_leg_head_reads_the_leg():
    teacher, student = _pair()
    train, validation = _data(32, seed=1), _data(4, seed=2)
    actor_before = [p.clone() for p in student.actor.parameters()]
    report = train_student(student, teacher, train, validation, epochs=60, lr=3e-3, batch_size=16,
                           generator=torch.Generator().manual_seed(0))
    curve = report["curves"]["train_mse"]
    assert curve[-1] < 0.1 * curve[0], curve[::10]
    assert report["final"]["validation"]["r2"] > 0.7, report["final"]  # held-out contexts: it generalises
    assert report["final"]["validation"]["leg_accuracy"] >= 0.9
    assert all(torch.equal(a, b) for a, b in zip(actor_before, student.actor.parameters()))  # frozen
    targets = teacher_latents(teacher, validation.fault_vectors)
    assert targets.shape == (len(validation), student.config.latent_dim)
    assert fault_vector_dim() == train.fault_vectors.shape[1]


def test_a_teacher_that_is_not_an_oracle_is_one_line_and_nothing_is_written(tmp_path, monkeypatch, capsys):
    from recipes import rma

    run = untrained_run(tmp_path / "sac", "part_sac")
    runs = tmp_path / "runs"
    code, out, err = run_cli(rma.cli, ["--preset", "smoke", "--teacher", str(run / "checkpoints" / "last.pt"),
                                       "--runs-dir", str(runs)], monkeypatch, capsys)
    assert code == 2 and err.strip().count("\n") == 0, err
    assert "is not a Ref+Oracle checkpoint" in err and "recipes/oracle.py" in err
    assert not runs.exists()
