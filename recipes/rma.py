"""Ref+RMA: teacher-student adaptation (Kumar et al., RSS 2021) over the RAG.

Phase 1 trains Ref+Oracle (recipes/oracle.py) as the teacher, into this run's ``teacher/`` folder,
or takes a trained one (``--teacher RUN/checkpoints/last.pt``). Phase 2 freezes its actor and
trains an adaptation module (meta-SAC's context encoder) to regress the teacher's latent from an
Algorithm-2 context of the frozen policy, and a leg head (meta-SAC's recognizer) on the estimate
(pipeline/learn/rma.py). The result is a meta-SAC checkpoint with a context: evaluation, rollout,
export and the deploy loop run it as Ref+MetaRL, Algorithm 2 included.

    python recipes/rma.py [--preset smoke|quick|paper] [--teacher CHECKPOINT] [--any-field VALUE ...]

Phase 2 takes a few minutes and saves at its end; a killed run redoes it (phase 1 resumes from
the teacher's last checkpoint).
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from dataclasses import dataclass

import torch
from tqdm import tqdm

from pipeline.cli import parse_config, run_recipe
from pipeline.evaluation.diagnostics import DiagnoseBeside
from pipeline.evaluation.evaluate import evaluate
from pipeline.evaluation.methods import Method, register
from pipeline.evaluation.records import project_relative
from pipeline.evaluation.run_report import finish_run
from pipeline.evaluation.student_contexts import STUDENT_SEED, student_contexts
from pipeline.learn.agent import Agent
from pipeline.learn.checkpoint import load_checkpoint, save_checkpoint
from pipeline.learn.rma import student_from_teacher, train_student
from pipeline.learn.run_setup import open_run_dir, run_name
from pipeline.learn.runspec import RunSpec, agent_from_payload
from pipeline.learn.tasks import training_tasks
from pipeline.learn.validation import POSITIVE, at_least, ranged, validate_config
from pipeline.world.errors import ConfigError
from pipeline.world.faults import FAULT_KINDS
from recipes import meta_sac, oracle

VALIDATION_SEED = STUDENT_SEED + 5_000
"""Seeds of the student's validation contexts (the regression's held-out score)."""


@dataclass
class Config(oracle.Config):
    recipe: str = "rma"
    method: str = "Ref+RMA"
    teacher: str | None = None
    """A trained Ref+Oracle checkpoint (``recipes/oracle.py``'s ``checkpoints/last.pt``) as the
    teacher; none trains one first, at this config, into this run's ``teacher/`` folder. With a
    checkpoint, the student takes the teacher's networks and training settings from it."""
    student_contexts_per_task: int = ranged(128, POSITIVE)
    """Algorithm-2 contexts per training task the student regresses on (each ``adapt_steps`` frames)."""
    student_validation_contexts: int = ranged(32, at_least(2))
    """Held-out contexts per training task (other seeds) for the regression's validation scores."""
    student_epochs: int = ranged(300, POSITIVE)
    """Passes over the student's contexts."""
    student_lr: float = ranged(1e-3, POSITIVE)
    """Adam's learning rate for the adaptation module and the leg head."""
    student_batch_size: int = ranged(64, POSITIVE)


OWN = {f.name for f in dataclasses.fields(Config)} - {f.name for f in dataclasses.fields(oracle.Config)}
"""The fields the student adds; with ``--teacher`` the rest come from the teacher's config."""
PER_RUN = ("recipe", "method", "seed", "run_name", "runs_dir", "logger", "resume", "urdf",
           "eval_seeds", "eval_seconds", "preset")

PRESETS = {
    "smoke": {**meta_sac.PRESETS["smoke"], "student_contexts_per_task": 4, "student_validation_contexts": 2,
              "student_epochs": 3, "student_batch_size": 8},
    "quick": {},
    "paper": {**meta_sac.PRESETS["paper"], "student_contexts_per_task": 512},
}

METHOD = register(Method.of(Config, color="darkgoldenrod", order=1.6))


def parse(argv: list[str] | None = None) -> Config:
    return parse_config(Config, PRESETS, argv, experiment_presets=meta_sac.EXPERIMENT_PRESETS)


def _teacher(cfg: Config, name: str) -> str:
    """The teacher's checkpoint: ``--teacher``, or phase 1 trained (or resumed) into ``teacher/``."""
    if cfg.teacher:
        return cfg.teacher
    folder = os.path.join(cfg.runs_dir, name)
    last = os.path.join(folder, "teacher", "checkpoints", "last.pt")
    if not os.path.isfile(os.path.join(folder, "teacher", "results.json")):
        fields = {f.name for f in dataclasses.fields(oracle.Config)}
        teacher_cfg = oracle.Config(**{k: v for k, v in dataclasses.asdict(cfg).items() if k in fields
                                       and k not in ("recipe", "method", "resume", "run_name", "runs_dir")},
                                    runs_dir=folder, run_name="teacher",
                                    resume=last if os.path.isfile(last) else None)
        meta_sac.main(teacher_cfg)
    return last


def main(cfg: Config) -> dict:
    validate_config(cfg)
    started = time.perf_counter()
    payload = load_checkpoint(cfg.teacher) if cfg.teacher else None  # a bad file fails before any write
    if payload is not None and payload.get("config", {}).get("latent_source") != "oracle":
        raise ConfigError(f"teacher {cfg.teacher} is not a Ref+Oracle checkpoint; valid: a run of "
                          "python recipes/oracle.py (its checkpoints/last.pt)")
    name = run_name(cfg, cfg.robot)
    run_dir = open_run_dir(cfg, name)
    teacher_path = _teacher(cfg, name)
    payload = payload or load_checkpoint(teacher_path)
    teacher, robot, teacher_spec = agent_from_payload(payload, cfg.urdf)
    taught = time.perf_counter()  # phase 1 done (or loaded)

    # The student's config: the teacher's training settings, this run's own fields, and a context.
    mine = dataclasses.asdict(cfg)
    config = {**teacher_spec.config, **{k: mine[k] for k in (*PER_RUN, *OWN)},
              "use_context": True, "latent_source": "context", "teacher": project_relative(teacher_path)}
    with open(os.path.join(run_dir, "config.json"), "w") as f:
        json.dump(config, f, indent=2)
    spec = RunSpec(config)
    torch.manual_seed(cfg.seed)
    student = student_from_teacher(teacher, Agent(spec.agent_config()))
    tasks = training_tasks(config["experiment"], config["train_tasks"])

    # Phase 2: the frozen policy's Algorithm-2 contexts, then the regression on the teacher's z.
    per_task = cfg.student_contexts_per_task + cfg.student_validation_contexts
    with tqdm(total=per_task * len(tasks), desc="rma contexts", dynamic_ncols=True) as bar:
        data = student_contexts(student, spec, robot, tasks, cfg.student_contexts_per_task,
                                seed=STUDENT_SEED + cfg.seed, progress=bar)
        held_out = student_contexts(student, spec, robot, tasks, cfg.student_validation_contexts,
                                    seed=VALIDATION_SEED + cfg.seed, progress=bar)
    collected = time.perf_counter()
    with tqdm(total=cfg.student_epochs, desc="rma student", dynamic_ncols=True) as bar:
        report = train_student(student, teacher, data, held_out, epochs=cfg.student_epochs, lr=cfg.student_lr,
                               batch_size=cfg.student_batch_size,
                               generator=torch.Generator().manual_seed(cfg.seed), progress=bar)
    trained = time.perf_counter()
    student_frames = (len(data) + len(held_out)) * spec.adapt_steps
    frames = int(payload["frames"]) + student_frames
    save_checkpoint(os.path.join(run_dir, "checkpoints", "last.pt"),
                    {"agent": student.state_dict(), "config": config, "run_name": name, "frames": frames,
                     "rounds": payload["rounds"], "updates": payload["updates"], "student": report})

    # Evaluation as Ref+MetaRL's: Algorithm 2 with the student's z and leg head.
    student.eval()
    closing = (DiagnoseBeside(student, spec, robot, FAULT_KINDS[spec.config["fault_kind"]],
                              per_task=2 * cfg.diagnose_contexts, ablations=True, show_progress=True)
               if cfg.diagnose_ablations else None)  # beside the evaluation, in one more process
    results = evaluate(student, robot, **spec.evaluation(), seeds=cfg.eval_seeds, **spec.method_kwargs())
    if closing is not None:
        results["diagnostics"] = closing.result()
    teacher_results = os.path.join(os.path.dirname(os.path.dirname(teacher_path)), "results.json")
    teacher_results = project_relative(teacher_results) if os.path.isfile(teacher_results) else None
    results.update({
        "run": name, "frames": frames, "updates": payload["updates"],
        "teacher": {"checkpoint": project_relative(teacher_path), "frames": int(payload["frames"]),
                    "results": teacher_results},
        "student": {**report, "frames": student_frames},
        "wall_s": {"teacher": round(taught - started, 1), "student_contexts": round(collected - taught, 1),
                   "student_fit": round(trained - collected, 1),
                   "total": round(time.perf_counter() - started, 1)}})
    finish_run(results, run_dir, robot.name, name)
    return {"run_dir": run_dir, "frames": frames, "rounds": payload["rounds"], "updates": payload["updates"],
            "results": results}


def cli() -> None:
    """``python recipes/rma.py ...``: bad input gets one line and exit 2."""
    run_recipe(main, Config, PRESETS, __doc__, experiment_presets=meta_sac.EXPERIMENT_PRESETS)


if __name__ == "__main__":
    cli()
