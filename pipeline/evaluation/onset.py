"""Faults that strike mid-episode: survival, detection delay and recovery, against Ref-Only and
Algorithm 2 (``python -m pipeline.onset``).

Per evaluation seed, every cell (a task at one of Fig. 3's cases) runs with its fault striking
at an onset drawn uniformly in ``onset_range`` (the same onset for every method at one seed and
cell: ``EnvConfig.onset_range``'s stream), for three controllers: Ref-Only, the policy with
Algorithm 2 (``once``: its one reading falls in the healthy first second, so it never sees the
fault) and with the online selection module (``online``). Then each learned controller runs
the same faults *from the start* (as each struck: a stuck joint at the angle it locked at), the
denominator of the recovery ratio, and the online module runs healthy episodes, where any
decision is false.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from pipeline.evaluation.episodes import RefOnly, run_episodes
from pipeline.world.faults import CASES, Fault, case_fault, parse_faults, task_leg
from pipeline.world.online_selection import OnlineSelectionConfig
from pipeline.world.robots import LEGS

METHODS = ("Ref-Only", "once", "online")
"""The controllers compared: the RAG alone, Algorithm 2 (the paper's), the online module."""


def detection(metrics: dict, true_leg: str, dt: float) -> dict:
    """An online episode's detection: the delay (s) from onset to the first decision after it
    that names the injured leg (None: never), and whether a wrong leg was decided before it."""
    onset = metrics.get("onset_step")
    decisions = metrics.get("adaptation", {}).get("decisions", [])
    if onset is None:
        return {"delay_s": None, "false_before": bool(decisions)}
    right = next((d for d in decisions if d["step"] > onset and d["leg"] == true_leg), None)
    wrong = [d for d in decisions if right is None or d["step"] < right["step"]]
    return {"delay_s": None if right is None else (right["step"] - onset) * dt,
            "false_before": any(d["leg"] != true_leg for d in wrong)}


def _record(metrics: dict) -> dict:
    after = metrics.get("after_onset") or {}
    return {"MELV": metrics["MELV"], "MERP": metrics["MERP"], "fell": metrics["fell"],
            "onset_step": metrics.get("onset_step"), "struck": metrics.get("struck", []),
            **{k: after.get(k) for k in ("MELV_window", "MERP_window", "MELV_rest", "MERP_rest",
                                          "MELV_after", "MERP_after", "fell_in_window")}}


def onset_study(policy, *, tasks: list[str], seeds=(0, 1, 2), onset_range=(2.0, 8.0), seconds: float = 15.0,
                healthy_seconds: float = 20.0, healthy_per_seed: int = 16,
                online: OnlineSelectionConfig = OnlineSelectionConfig(), cases=tuple(CASES),
                keep_rollouts: tuple[tuple[str, str], ...] = (), methods=METHODS, progress=None) -> dict:
    """The study's episodes and its summary (``summarize``). ``policy``: a meta-SAC family
    ``Policy`` with a context (``pipeline.evaluation.policies``). ``keep_rollouts``: (task,
    case) cells whose first seed's onset rollouts (every method) are returned for the figure.
    ``methods``: a subset of ``METHODS`` (a sweep of the online settings runs online alone)."""
    base = policy.spec.eval_env_config()
    config = dataclasses.replace(base, episode_seconds=seconds, onset_range=tuple(onset_range))
    start = dataclasses.replace(base, episode_seconds=seconds)
    healthy = dataclasses.replace(base, episode_seconds=healthy_seconds)
    dt = base.sim.control_dt
    jobs = [(task, case) for task in tasks for case in cases]
    faults = [case_fault(task, case) for task, case in jobs]
    legs = [task_leg(task) for task, _ in jobs]
    run = dict(robot=policy.robot, residual=policy.residual, residual_bound=policy.residual_bound,
               progress=progress)
    controllers = {"Ref-Only": lambda: RefOnly(), "once": lambda: policy.controller(legs, config),
                   "online": lambda: policy.online_controller(legs, online)}
    controllers = {m: controllers[m] for m in methods}
    episodes, rollouts, healthy_runs = [], {}, []
    for seed in seeds:
        struck = {}
        for method, make in controllers.items():
            out = run_episodes(faults=faults, config=config, seed=seed, controller=make(), **run)
            for (task, case), leg, (data, m) in zip(jobs, legs, out):
                rec = {"task": task, "case": case, "leg": leg, "seed": seed, "method": method,
                       "setting": "onset", **_record(m)}
                if method == "online":
                    rec.update(detection(m, leg, dt))
                episodes.append(rec)
                if seed == seeds[0] and (task, case) in keep_rollouts:
                    rollouts[(task, case, method)] = (data, m)
            struck[method] = [parse_faults(m["struck"]) if m.get("struck") else f
                              for f, (_, m) in zip(faults, out)]
        for method in [m for m in ("once", "online") if m in controllers]:  # the same faults, from the start
            out = run_episodes(faults=struck[method], config=start, seed=seed,
                               controller=controllers[method](), **run)
            for (task, case), leg, (_, m) in zip(jobs, legs, out):
                episodes.append({"task": task, "case": case, "leg": leg, "seed": seed, "method": method,
                                 "setting": "from_start", **_record(m)})
        out = []
        if "online" in controllers:  # healthy robots: every decision is false
            out = run_episodes(faults=[Fault()] * healthy_per_seed, config=healthy, seed=seed,
                               controller=policy.online_controller(None, online), **run)
        for _, m in out:
            adaptation = m["adaptation"]
            healthy_runs.append({"seed": seed, "fell": m["fell"], "MELV": m["MELV"],
                                 "decisions": len(adaptation["decisions"]),
                                 "switches": adaptation["switches"]})
    return {"episodes": episodes, "healthy": healthy_runs, "rollouts": rollouts,
            "settings": {"tasks": tasks, "cases": list(cases), "seeds": list(seeds),
                         "onset_range": list(onset_range), "seconds": seconds,
                         "healthy_seconds": healthy_seconds, "healthy_per_seed": healthy_per_seed,
                         "online": dataclasses.asdict(online), "onset_lock": config.onset_lock,
                         "window_seconds": 5.0}}


def _mean(values) -> float | None:
    values = [v for v in values if v is not None]
    return float(np.mean(values)) if values else None


def summarize(study: dict) -> dict:
    """Survival after onset, detection delay (median, per leg), recovery against the same fault
    from the start, and false decisions on healthy robots, beside the issue's targets."""
    eps = study["episodes"]
    onset = [e for e in eps if e["setting"] == "onset" and e["onset_step"] is not None]
    out = {"methods": {}}
    for method in METHODS:
        mine = [e for e in onset if e["method"] == method]
        if not mine:
            continue
        row = {"episodes": len(mine), "survival": 1.0 - float(np.mean([e["fell_in_window"] for e in mine])),
               "MELV_window": _mean(e["MELV_window"] for e in mine),
               "MELV_after": _mean(e["MELV_after"] for e in mine),
               "MERP_after": _mean(e["MERP_after"] for e in mine)}
        start = [e for e in eps if e["setting"] == "from_start" and e["method"] == method]
        if start:
            row["MELV_from_start"] = _mean(e["MELV"] for e in start)
            row["recovery_ratio"] = (row["MELV_after"] / row["MELV_from_start"]
                                     if row["MELV_from_start"] else None)
        out["methods"][method] = row
    online = [e for e in onset if e["method"] == "online"]
    delays = {leg: [e["delay_s"] for e in online if e["leg"] == leg] for leg in LEGS}
    out["detection"] = {
        leg: {"episodes": len(d), "detected": sum(v is not None for v in d),
              "median_delay_s": _median_with_misses(d)}
        for leg, d in delays.items() if d}
    every = [e["delay_s"] for e in online]
    out["detection"]["all"] = {"episodes": len(online), "detected": sum(d is not None for d in every),
                               "median_delay_s": _median_with_misses(every)}
    healthy = study["healthy"]
    out["healthy"] = {"episodes": len(healthy), "false_decisions": int(sum(h["decisions"] for h in healthy)),
                      "false_switches": int(sum(h["switches"] for h in healthy)),
                      "episodes_with_a_switch": int(sum(h["switches"] > 0 for h in healthy)),
                      "falls": int(sum(h["fell"] for h in healthy))}
    online_row = out["methods"].get("online", {})
    out["targets"] = {
        "survival_at_least_0.98": online_row.get("survival", 0.0) >= 0.98,
        "median_delay_at_most_1s": (out["detection"]["all"]["median_delay_s"] is not None
                                    and out["detection"]["all"]["median_delay_s"] <= 1.0),
        "no_false_switch": out["healthy"]["false_switches"] == 0,
        "recovery_at_least_0.9": (online_row.get("recovery_ratio") or 0.0) >= 0.9,
    }
    return out


def _median_with_misses(delays: list) -> float | None:
    """The median delay counting a missed detection as infinitely late (None if most are missed)."""
    if not delays:
        return None
    value = float(np.median([np.inf if d is None else d for d in delays]))
    return None if not np.isfinite(value) else value
