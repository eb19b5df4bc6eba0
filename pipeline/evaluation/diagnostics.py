"""Does z carry the fault, and does the policy use it? The selection module's diagnostics.

Every number here comes from fresh simulators, never from a replay or context buffer:

* **Held-out contexts** (``held_out_contexts``), collected as Algorithm 2 collects them: a new
  episode from standing, reference leg FL, z = 0 and the mean action for ``adapt_steps``
  steps, at stuck angles drawn from the curriculum's widest level with seeds far from every
  training and evaluation seed. z is the posterior mean of each context.
* **The recognizer** on them: accuracy overall and per injured leg (``recognizer_report``).
* **A probe**: how well a simple classifier reads the stuck task from z alone (5-fold
  cross-validated logistic regression and 5-nearest-neighbours, scikit-learn). A probe near
  chance says z does not carry the task, whatever the recognizer does.
* **KL per latent dimension** of the posteriors to the prior: a dimension at about 0 nats
  carries nothing.
* **z ablations** (``z_ablations``) on evaluation episodes at Fig. 3's cases: MELV and MERP
  with z as Algorithm 2 infers it, with z = 0 after adaptation, and with each robot given the
  posterior z of a robot with another injured leg; and the reference leg from the recognizer,
  from an oracle (the true injured leg), or never switched from FL.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import torch

from pipeline.evaluation.episodes import run_episodes
from pipeline.evaluation.policy_rollout import checkpoint_episodes
from pipeline.learn.adaptation import Adaptive
from pipeline.learn.background import BackgroundJobs, can_ship
from pipeline.learn.tasks import VALIDATION
from pipeline.world.errors import RunFailure
from pipeline.world.faults import (
    CASES,
    NUM_LEVELS,
    case_fault,
    reference_leg_avoiding,
    task_fault,
    task_leg,
)
from pipeline.world.robots import LEGS

DIAGNOSTIC_SEED = 20_000
"""Seeds of the held-out contexts' angles, simulators and noise: far from every training
(0-99), evaluation (0-2) and Fig. 10 (10,000) seed."""
Z_MODES = ("inferred", "zero", "other_task")
LEG_MODES = ("recognizer", "oracle", "never")


def held_out_contexts(agent, spec, robot, tasks, per_task: int, seed: int = DIAGNOSTIC_SEED,
                      progress=None, skip_fallen: bool = False) -> dict:
    """z (posterior mean and variance), task, true and predicted injured leg, and the context
    itself ([contexts, adapt_steps, transition]) of ``per_task`` fresh Algorithm-2 contexts per
    task; one batched episode of ``adapt_steps`` steps per task.

    A task whose robots all fall before the context is full raises ``RunFailure``, or, with
    ``skip_fallen``, is left out and named in ``fell`` (a policy that cannot stand, such as
    NoRef+MetaRL early in training, is a result to report, not a crash); with every task left
    out there is nothing but ``fell``. The tasks kept draw the same numbers either way."""
    base = spec.eval_env_config()
    config = dataclasses.replace(base, episode_seconds=spec.adapt_steps * base.sim.control_dt)
    rng = np.random.default_rng(seed)
    locs, variances, names, predicted, raw, fell = [], [], [], [], [], []
    for t, task in enumerate(tasks):
        faults = [task_fault(task, NUM_LEVELS - 1, rng, spec.fault_kind) for _ in range(per_task)]
        _, controller = checkpoint_episodes(agent, spec, robot, faults, config, seed=seed + t,
                                            true_legs=[task_leg(task)] * per_task, use_context=True)
        if progress is not None:
            progress.update(1)
        if controller.predicted is None:
            if not skip_fallen:
                raise RunFailure(f"every robot with {task} fell before {spec.adapt_steps} context steps")
            fell.append(task)
            continue
        locs.append(controller.z.numpy())
        variances.append(controller.z_var.numpy())
        raw.append(torch.stack(controller.context[: spec.adapt_steps], -2).numpy())
        names += [task] * per_task
        predicted += controller.predicted
    if not locs:
        return {"fell": fell}
    return {"fell": fell, "z": np.concatenate(locs), "var": np.concatenate(variances),
            "task": np.array(names), "true_leg": np.array([task_leg(t) for t in names]),
            "predicted_leg": np.array(predicted), "context": np.concatenate(raw)}


def adaptation_contexts(agent, spec, robot, tasks, per_task: int, seed: int) -> list | None:
    """``per_task`` fresh Algorithm-2 contexts of every task: [(task index, contexts
    [per_task, adapt_steps, D], leg)], torch's random stream kept as it was; None when a task's
    robots all fell before the context was full. The episodes seed their own streams, so the
    contexts depend on the weights and ``seed`` alone (in this process or another)."""
    try:
        with torch.random.fork_rng():
            got = held_out_contexts(agent, spec, robot, tasks, per_task, seed=seed)
    except RunFailure:
        return None
    return [(t, torch.from_numpy(got["context"][got["task"] == task]), task_leg(task))
            for t, task in enumerate(tasks)]


def add_adaptation_contexts(store, collected: list | None) -> bool:
    """Add what ``adaptation_contexts`` returned to ``store``
    (``pipeline.learn.adaptation_contexts.AdaptationContexts``); False when it was None."""
    if collected is None:
        return False
    for t, contexts, leg in collected:
        store.add(t, contexts, leg)
    return True


def adaptation_contexts_job(agent_state: dict, config: dict, tasks, per_task: int, seed: int,
                            fault_kind=None) -> list | None:
    """``adaptation_contexts`` in another process (``pipeline.learn.background``), on the agent
    ``rebuilt`` from ``agent_state`` and a run's config dict."""
    agent, robot, spec = rebuilt(agent_state, config, fault_kind)
    return adaptation_contexts(agent, spec, robot, tasks, per_task, seed)


def rebuilt(agent_state: dict, config: dict, fault_kind=None):
    """(agent, robot, RunSpec) in another process: the agent from a run's config dict and
    ``agent_state``, the robot from the config. ``fault_kind``, the run's ``FaultKind``, joins that
    process's registry if it is not there (a kind registered at run time in the learner's process)."""
    from pipeline.learn.runspec import agent_from_payload
    from pipeline.world.faults import FAULT_KINDS

    if fault_kind is not None:
        FAULT_KINDS.setdefault(fault_kind.name, fault_kind)
    return agent_from_payload({"config": config, "agent": agent_state})


def recognizer_report(true_leg: np.ndarray, predicted_leg: np.ndarray) -> dict:
    """Accuracy overall and per true leg (legs absent from ``true_leg`` are left out)."""
    per_leg = {leg: float(np.mean(predicted_leg[true_leg == leg] == leg))
               for leg in LEGS if (true_leg == leg).any()}
    return {"accuracy": float(np.mean(true_leg == predicted_leg)), "per_leg": per_leg,
            "contexts": int(len(true_leg))}


def probe_accuracy(z: np.ndarray, labels: np.ndarray, folds: int = 5) -> dict:
    """Cross-validated accuracy of logistic regression and 5-NN reading ``labels`` from z, and
    chance (the largest class's share). ``folds`` drops to the smallest class's size."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import StratifiedKFold, cross_val_score
    from sklearn.neighbors import KNeighborsClassifier
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    _, counts = np.unique(labels, return_counts=True)
    chance = float(counts.max() / counts.sum())
    folds = int(min(folds, counts.min()))
    if len(counts) < 2 or folds < 2:
        return {"logistic": None, "knn": None, "chance": chance, "folds": folds}
    cv = StratifiedKFold(folds, shuffle=True, random_state=0)
    neighbours = min(5, int(counts.sum() * (folds - 1) / folds) - 1)
    models = {"logistic": make_pipeline(StandardScaler(), LogisticRegression(max_iter=2000)),
              "knn": make_pipeline(StandardScaler(), KNeighborsClassifier(neighbours))}
    out = {name: float(cross_val_score(model, z, labels, cv=cv).mean()) for name, model in models.items()}
    return {**out, "chance": chance, "folds": folds}


def kl_per_dim(z: np.ndarray, var: np.ndarray) -> list[float]:
    """Mean over contexts of KL(N(z_d, var_d) || N(0, 1)) for each latent dimension d (nats)."""
    var = np.clip(var, 1e-12, None)
    return [float(v) for v in (0.5 * (var + z ** 2 - 1.0 - np.log(var))).mean(0)]


def other_task_donors(true_legs: list[str], tasks: list[str] | None = None) -> list[int]:
    """For each robot, the robot whose posterior z it gets in the ``other_task`` ablation: the next
    one (cyclically) with another injured leg; when every robot shares one leg (the diagonal
    experiment's FL-joint tasks), the next one with another stuck task of that leg (``tasks``);
    itself only when no robot has another task."""
    n = len(true_legs)

    def next_with(labels: list[str], i: int) -> int | None:
        return next((j % n for j in range(i + 1, i + n) if labels[j % n] != labels[i]), None)

    donors = []
    for i in range(n):
        donor = next_with(true_legs, i)
        if donor is None and tasks is not None:
            donor = next_with(tasks, i)
        donors.append(i if donor is None else donor)
    return donors


class AblatedAdaptive(Adaptive):
    """Algorithm 2 with z or the reference leg replaced after adaptation, and nothing else changed.

    ``z_mode``: ``inferred`` (Algorithm 2), ``zero``, or ``other_task`` (robot i acts with the
    posterior z of ``other_task_donors(true_legs, tasks)[i]``). ``leg_mode``: ``recognizer`` (Algorithm
    2), ``oracle`` (the leg that avoids the true injured leg) or ``never`` (the reference stays FL).
    """

    def __init__(self, agent, *, z_mode: str = "inferred", leg_mode: str = "recognizer",
                 tasks: list[str] | None = None, **kwargs):
        if z_mode not in Z_MODES or leg_mode not in LEG_MODES:
            raise ValueError(f"z_mode one of {Z_MODES}, leg_mode one of {LEG_MODES}")
        super().__init__(agent, switch_reference=leg_mode == "recognizer", **kwargs)
        self.z_mode, self.leg_mode, self.tasks = z_mode, leg_mode, tasks

    def reset(self, env) -> None:
        super().reset(env)
        if self.agent.extrinsics is not None:  # the oracle: its z is set at the start, not adapted
            self._ablate(self.z)

    def _adapted(self, loc: torch.Tensor) -> None:
        super()._adapted(loc)
        self._ablate(loc)

    def _ablate(self, loc: torch.Tensor) -> None:
        if self.z_mode == "zero":
            self.z = torch.zeros_like(loc)
        elif self.z_mode == "other_task":
            self.z = loc[other_task_donors(list(self.true_legs), self.tasks)]
        if self.leg_mode == "oracle" and self.rag is not None:
            for i, leg in enumerate(self.true_legs):
                self.rag.set_reference_leg(reference_leg_avoiding([leg]), index=i)


def z_ablations(agent, spec, robot, tasks, *, seeds=(0,), cases=tuple(CASES), case_values: dict | None = None,
                progress=None) -> dict:
    """MELV and MERP (mean over ``tasks`` x ``cases`` x ``seeds``) under each z and leg mode;
    ``case_values`` gives the cases' values when they are not Fig. 3's (the validation split's)."""
    jobs = [(task, case) for task in tasks for case in cases]
    faults = [case_fault(task, case, case_values) for task, case in jobs]
    true_legs = [task_leg(task) for task, _ in jobs]
    method = spec.method_kwargs()
    modes = [(z, "recognizer") for z in Z_MODES] + [("inferred", leg) for leg in LEG_MODES[1:]]
    out = {}
    for z_mode, leg_mode in modes:
        melv, merp = [], []
        for seed in seeds:
            controller = AblatedAdaptive(agent, z_mode=z_mode, leg_mode=leg_mode,
                                         adapt_steps=spec.adapt_steps, true_legs=true_legs,
                                         tasks=[task for task, _ in jobs], use_context=method["use_context"])
            for _, m in run_episodes(robot, faults, spec.eval_env_config(), seed=seed, controller=controller,
                                     residual=method["residual"], residual_bound=method["residual_bound"]):
                melv.append(m["MELV"])
                merp.append(m["MERP"])
            if progress is not None:
                progress.update(1)
        out[f"z={z_mode},leg={leg_mode}"] = {"MELV": float(np.mean(melv)), "MERP": float(np.mean(merp)),
                                            "episodes": len(melv)}
    return out


def switch_recovery(rows: dict) -> dict:
    """How much of the oracle's reference-leg switch gain the recognizer's switch keeps, from one
    split's ``z_ablations`` rows: gains in MELV over never switching, and their ratio (None when
    the oracle gains nothing: then there is nothing to recover)."""
    never = rows["z=inferred,leg=never"]["MELV"]
    oracle = rows["z=inferred,leg=oracle"]["MELV"] - never
    recognizer = rows["z=inferred,leg=recognizer"]["MELV"] - never
    return {"oracle_gain": oracle, "recognizer_gain": recognizer,
            "recovered": recognizer / oracle if oracle > 0 else None}


def diagnose(agent, spec, robot, *, per_task: int = 25, ablation_seeds=(0,), ablations: bool = True,
             show_progress: bool = False, bar_position: int = 0) -> dict:
    """Every diagnostic of a context-using run on its training tasks (and, on the diagonal
    experiment, its FL-joint tasks apart: there the reference leg is injured at the start).
    The episodes seed torch's global generator; the caller's stream is restored after, so a
    training run that diagnoses itself draws the same numbers as one that does not."""
    with torch.random.fork_rng():
        return _diagnose(agent, spec, robot, per_task=per_task, ablation_seeds=ablation_seeds,
                         ablations=ablations, show_progress=show_progress, bar_position=bar_position)


def _diagnose(agent, spec, robot, *, per_task: int, ablation_seeds, ablations: bool,
              show_progress: bool, bar_position: int) -> dict:
    from tqdm import tqdm

    tasks = list(spec.splits()["train"])
    fl_tasks = [t for t in tasks if task_leg(t) == "FL"] if spec.config["experiment"] == "diagonal" else []
    validation = spec.validation()
    oracle = agent.extrinsics is not None  # z from the true fault: no context to read, ablations only
    modes = len(Z_MODES) + len(LEG_MODES) - 1  # z modes with the recognizer's leg, then the other legs
    ablated = (1 + bool(fl_tasks) + (validation is not None)) if ablations else 0
    sets = (0 if oracle else len(tasks)) + modes * len(ablation_seeds) * ablated
    bar = tqdm(total=sets, desc="diagnose (episode sets)", unit="set", dynamic_ncols=True,
               disable=not show_progress, position=bar_position)
    out = {"tasks": tasks}
    if not oracle:
        contexts = held_out_contexts(agent, spec, robot, tasks, per_task, progress=bar, skip_fallen=True)
        out.update({"per_task": per_task, "fell_before_context": contexts["fell"]})
        if "z" in contexts:  # some task's robots stood long enough to fill a context
            out.update({"recognizer": recognizer_report(contexts["true_leg"], contexts["predicted_leg"]),
                        "probe_task": probe_accuracy(contexts["z"], contexts["task"]),
                        "probe_leg": probe_accuracy(contexts["z"], contexts["true_leg"]),
                        "kl_per_dim": kl_per_dim(contexts["z"], contexts["var"])})
    if ablations:
        own = (spec.split_cases() or {}).get("train")  # the experiment's training cases, else Fig. 3's
        out["ablations"] = {"train": z_ablations(agent, spec, robot, tasks, seeds=ablation_seeds,
                                                 cases=tuple(own or CASES), case_values=own, progress=bar)}
        if fl_tasks:
            out["ablations"]["FL_tasks"] = z_ablations(agent, spec, robot, fl_tasks, seeds=ablation_seeds,
                                                       progress=bar)
        if validation is not None:  # the training joints at the validation split's own angles
            cases = validation["cases"]
            out["ablations"][VALIDATION] = z_ablations(agent, spec, robot, validation["tasks"],
                                                       seeds=ablation_seeds, cases=tuple(cases),
                                                       case_values=cases, progress=bar)
        out["switch"] = {split: switch_recovery(rows) for split, rows in out["ablations"].items()}
    bar.close()
    return out


def diagnose_job(agent_state: dict, config: dict, fault_kind, kwargs: dict) -> dict:
    """``diagnose`` in another process, on the agent ``rebuilt`` there; its bar on the line below
    the caller's."""
    agent, robot, spec = rebuilt(agent_state, config, fault_kind)
    return diagnose(agent, spec, robot, **kwargs, bar_position=1)


class DiagnoseBeside:
    """A run's closing ``diagnose``, started now in one spawned process while the caller evaluates;
    ``result()`` waits for it. The two are the last minutes of a run, and each needs one core.

    The job reads a copy of the weights at construction, and its episodes seed their own streams,
    so the result is the one ``diagnose`` would give in this process at one torch thread (tested).
    A fault kind that does not pickle (one defined in a function) runs it here at ``result()``."""

    def __init__(self, agent, spec, robot, fault_kind=None, **kwargs):
        self._jobs = None
        self._here = functools.partial(diagnose, agent, spec, robot, **kwargs)
        if can_ship(fault_kind):
            self._jobs = BackgroundJobs(diagnose_job, lag=1)
            state = {k: v.detach().clone() for k, v in agent.state_dict().items()}
            self._jobs.submit(0, state, spec.config, fault_kind, kwargs)

    def result(self) -> dict:
        if self._jobs is None:
            return self._here()
        try:
            (out,) = self._jobs.drain(everything=True)
        except Exception as err:  # the process died or its job failed
            raise RunFailure(f"the closing diagnostics' process failed: {err}") from None
        finally:
            self._jobs.shutdown()
        return out


def diagnostic_metrics(diagnostics: dict) -> dict[str, float]:
    """The fixed ``diag/*`` metric names a run logs (wandb, metrics.csv)."""
    out = {"diag/tasks_fell_before_context": float(len(diagnostics.get("fell_before_context", [])))}
    if "recognizer" in diagnostics:
        out["diag/recognizer_accuracy"] = diagnostics["recognizer"]["accuracy"]
        out.update({f"diag/recognizer/{leg}": v for leg, v in diagnostics["recognizer"]["per_leg"].items()})
        for key in ("probe_task", "probe_leg"):
            for model in ("logistic", "knn"):
                if diagnostics[key][model] is not None:
                    out[f"diag/{key}/{model}"] = diagnostics[key][model]
        out.update({f"diag/kl_dim{d}": v for d, v in enumerate(diagnostics["kl_per_dim"])})
    for split, rows in diagnostics.get("ablations", {}).items():
        out.update({f"diag/ablation/{split}/{mode}/MELV": v["MELV"] for mode, v in rows.items()})
    for split, switch in diagnostics.get("switch", {}).items():
        if switch["recovered"] is not None:
            out[f"diag/switch_recovered/{split}"] = switch["recovered"]
    return out


def format_diagnostics(diagnostics: dict) -> str:
    """A few console lines: the recognizer per leg, the probes, KL per dimension, the ablations."""
    fell = diagnostics.get("fell_before_context", [])
    if "per_task" not in diagnostics:  # the oracle's: ablations only
        lines = ["the oracle's z (from the true fault) ablated:"]
    elif "recognizer" not in diagnostics:
        lines = [f"selection module: on every training task ({', '.join(fell)}) every robot fell before "
                 "its context was full, so there is no z to diagnose"]
    else:
        lines = _context_lines(diagnostics)
        if fell:
            lines.append(f"  left out, every robot fell before its context was full: {', '.join(fell)}")
    for split, rows in diagnostics.get("ablations", {}).items():
        lines.append(f"  z ablations, {split} (MELV / MERP): "
                     + "; ".join(f"{mode} {v['MELV']:.3f} / {v['MERP']:.3f}" for mode, v in rows.items()))
    for split, switch in diagnostics.get("switch", {}).items():
        kept = "-" if switch["recovered"] is None else f"{switch['recovered']:.0%}"
        lines.append(f"  reference-leg switch, {split}: MELV gain over no switch, oracle "
                     f"{switch['oracle_gain']:+.3f}, recognizer {switch['recognizer_gain']:+.3f} "
                     f"({kept} kept)")
    return "\n".join(lines)


def _pct(v) -> str:
    return "-" if v is None else f"{v:.0%}"


def _context_lines(diagnostics: dict) -> list[str]:
    rec, task, leg = diagnostics["recognizer"], diagnostics["probe_task"], diagnostics["probe_leg"]
    return [f"selection module on {rec['contexts']} fresh Algorithm-2 contexts of the training tasks:",
            f"  recognizer {_pct(rec['accuracy'])} ("
            + ", ".join(f"{k} {_pct(v)}" for k, v in rec["per_leg"].items()) + ")",
            f"  probe of the task from z: logistic {_pct(task['logistic'])}, 5-NN {_pct(task['knn'])} "
            f"(chance {_pct(task['chance'])}); of the leg: logistic {_pct(leg['logistic'])} "
            f"(chance {_pct(leg['chance'])})",
            "  KL per latent dimension (nats): " + " ".join(f"{v:.2f}" for v in diagnostics["kl_per_dim"])]
