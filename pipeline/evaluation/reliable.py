"""The field's statistics over a comparison, with rliable (Agarwal et al. 2021, "Deep RL at
the edge of the statistical precipice").

A method's scores on one split are a matrix [training runs, cells]: each cell one of Fig. 3's
(stuck joint, case) pairs, each value the run's MELV (or MERP) there, already in [0, 1]. From
them: the interquartile mean (IQM), median and mean with stratified bootstrap 95 % intervals
(runs resampled within each cell), the probability that one method beats another on a cell
(Mann-Whitney over runs, averaged over cells) with its interval, and performance profiles
(the share of runs x cells above each score tau). An ordering counts as settled only where
an interval says so: the IQM intervals apart, or the probability of improvement's interval
above 0.5 (``settled``).

A caveat of the stratified bootstrap (rliable's, and ours): it resamples each cell's runs
independently, so a run that is good in every cell (a lucky seed) counts as independent luck
per cell, and with few runs the intervals are narrower than the seed-to-seed variation
warrants. A verdict on 3 runs is weaker than its interval looks; the headline pair gets 5.

rliable gives the point estimates (its ``aggregate_iqm``, ``probability_of_improvement`` and
score distributions). The bootstrap is written here, vectorized over replicates: rliable
resamples through ``arch`` in a Python loop per replicate, which took about 10 minutes for
one comparison's two splits at 2,000 replicates on this CPU; the same stratified resampling in
numpy takes well under a second. ``tests/pipeline/evaluation/test_reliable.py`` holds the two
to each other: the vectorized aggregates equal rliable's on every replicate, and the intervals
agree with rliable's own bootstrap.
"""

from __future__ import annotations

import zlib

import numpy as np

from pipeline.evaluation.evaluate import evaluated_splits, split_cells

PAPER_PAIRS: tuple[tuple[str, str, str], ...] = (
    ("Ref+MetaRL", "Ref+FullSAC", "MetaRL above FullSAC"),
    ("Ref+FullSAC", "Ref+PartSAC", "FullSAC above PartSAC"),
    ("Ref+MetaRL", "NoRef+MetaRL", "NoRef fails"),
    ("Ref+MetaRL", "Foothold+MetaRL", "Foothold worst"),
    ("Ref+MetaRL", "REDQ", "REDQ about half of MetaRL"),
    ("Ref+MetaRL", "DT", "DT relatively poor"),
    ("Ref+MetaRL", "GrBAL", "the model-based methods relatively poor"),
    ("Ref+MetaRL", "FADM", "the model-based methods relatively poor"),
    ("Ref+MetaRL", "ReBAL", "the model-based methods relatively poor"),
    ("Ref+MetaRL", "Ref-Only", "the learned residual helps"),
)
"""(X, Y, the paper's claim): the pairs whose probability of improvement P(X > Y) is reported."""

PROJECT_PAIRS: tuple[tuple[str, str, str], ...] = (
    ("Ref+MetaREDQ", "Ref+MetaRL", "beyond the paper: REDQ's critics add to meta-SAC"),
    ("Ref+MetaREDQ", "REDQ", "beyond the paper: the encoder adds to REDQ's critics"),
    ("REDQ", "REDQ-train", "control: the test tasks' data helps REDQ"),
    ("REDQ-train", "Ref+MetaRL", "control: ten critics against the encoder, the same tasks"),
    ("REDQ", "REDQ-NoRef", "control: REDQ needs the RAG"),
)
"""The project's own questions about the methods it adds (Ref+MetaREDQ and issue 16's two
controlled REDQ runs), reported beside the paper's pairs with the same statistics; the claims
table (``claims.py``) judges only the paper's."""

MIN_RUNS = 2
"""Runs a method needs before any ordering of it is called: the bootstrap resamples runs within
each cell, so one run's interval is a point, and a verdict from it would be a verdict on one
seed. Below this, every verdict that rests on the method is inconclusive."""

AGGREGATES = ("IQM", "median", "mean")
TAUS = np.linspace(0.0, 1.0, 41)
"""Performance profiles' score thresholds (MELV and MERP lie in [0, 1])."""


def score_matrices(result: dict, split: str, metric: str = "MELV") -> dict[str, np.ndarray]:
    """Per method, its [runs, cells] scores on ``split`` (cells: the split's tasks x cases, in
    a fixed order; runs: those with a value in every cell)."""
    cells = split_cells(result, split)
    out = {}
    for method in result["methods"]:
        by_run: dict[str, dict] = {}
        for r in result["records"]:
            if r["method"] == method and r["split"] == split:
                for run, value in zip(r["runs"], r[f"{metric}_values"]):
                    by_run.setdefault(run, {})[(r["task"], r["case"])] = value
        rows = [[values[c] for c in cells] for run, values in sorted(by_run.items())
                if all(c in values for c in cells)]
        if rows:
            out[method] = np.asarray(rows, dtype=np.float64)
    return out


def stratified_resample(scores: np.ndarray, reps: int, rng: np.random.Generator) -> np.ndarray:
    """[reps, runs, cells]: in each replicate and cell, the runs drawn with replacement (the
    stratified bootstrap of rliable's ``StratifiedBootstrap``, tasks kept)."""
    runs, cells = scores.shape
    index = rng.integers(0, runs, size=(reps, runs, cells))
    return scores[index, np.arange(cells)]


def aggregates(samples: np.ndarray) -> np.ndarray:
    """[..., len(AGGREGATES)] of [..., runs, cells], as rliable defines them: the IQM (a 25 %
    trimmed mean over all runs x cells), the median and the mean of the cells' run means."""
    from scipy import stats

    flat = samples.reshape(*samples.shape[:-2], -1)
    cell_means = samples.mean(-2)
    return np.stack([stats.trim_mean(flat, 0.25, axis=-1), np.median(cell_means, -1),
                     cell_means.mean(-1)], -1)


def improvement_probability(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) of [..., runs_x, cells] and [..., runs_y, cells]: per cell, the Mann-Whitney U
    of X over Y divided by runs_x * runs_y (ties count half), averaged over cells, as rliable's
    ``probability_of_improvement``."""
    greater = (x[..., :, None, :] > y[..., None, :, :]).mean((-3, -2))
    ties = (x[..., :, None, :] == y[..., None, :, :]).mean((-3, -2))
    return (greater + 0.5 * ties).mean(-1)


def _stream(seed: int, *names: str) -> np.random.Generator:
    """The bootstrap's random stream for one method (or one pair), from the seed and the
    names alone: adding a method to a comparison leaves every other method's intervals as they
    were (one shared stream shifted them all by up to 0.003)."""
    return np.random.default_rng([seed, *(zlib.crc32(n.encode()) for n in names)])


def _interval(samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    low, high = np.percentile(samples, [2.5, 97.5], axis=0)
    return low, high


def interval_estimates(scores: dict[str, np.ndarray], *, reps: int = 2000, seed: int = 0) -> dict:
    """Per method: each aggregate as [point, low, high] (95 %, percentile), and its runs and cells."""
    from rliable import metrics

    out = {}
    for method, s in scores.items():
        rng = _stream(seed, method)
        point = [metrics.aggregate_iqm(s), metrics.aggregate_median(s), metrics.aggregate_mean(s)]
        low, high = _interval(aggregates(stratified_resample(s, reps, rng)))
        out[method] = {**{name: [float(point[i]), float(low[i]), float(high[i])]
                          for i, name in enumerate(AGGREGATES)},
                       "runs": int(s.shape[0]), "cells": int(s.shape[1])}
    return out


def improvement(scores: dict[str, np.ndarray], pairs=PAPER_PAIRS + PROJECT_PAIRS, *, reps: int = 2000,
                seed: int = 0) -> list[dict]:
    """P(X > Y) with its 95 % interval for each pair present in ``scores`` (X and Y resampled
    independently, each stratified by cell); the verdict is inconclusive where X or Y has fewer
    than ``MIN_RUNS`` runs."""
    from rliable import metrics

    out = []
    for x, y, claim in pairs:
        if x not in scores or y not in scores:
            continue
        rng = _stream(seed, x, y)
        point = float(metrics.probability_of_improvement(scores[x], scores[y]))
        boot = improvement_probability(stratified_resample(scores[x], reps, rng),
                                       stratified_resample(scores[y], reps, rng))
        low, high = (float(v) for v in _interval(boot))
        runs = [int(scores[x].shape[0]), int(scores[y].shape[0])]
        verdict = settled(low, high) if min(runs) >= MIN_RUNS else "inconclusive"
        out.append({"x": x, "y": y, "claim": claim, "P": [point, low, high], "runs": runs,
                    "verdict": verdict})
    return out


def _iqm_samples(scores: np.ndarray, reps: int, rng: np.random.Generator) -> np.ndarray:
    return aggregates(stratified_resample(scores, reps, rng))[..., 0]


def gain(scores: dict[str, np.ndarray], x: str, base: str, *, reps: int = 2000, seed: int = 0) -> dict:
    """IQM(x) - IQM(base) as [point, low, high] (95 %, each method resampled on its own stream, as
    in ``interval_estimates``), and whether the interval lies above 0: what knowing the fault buys,
    with ``x`` the oracle and ``base`` the memoryless policy."""
    from rliable import metrics

    point = float(metrics.aggregate_iqm(scores[x]) - metrics.aggregate_iqm(scores[base]))
    boot = (_iqm_samples(scores[x], reps, _stream(seed, x))
            - _iqm_samples(scores[base], reps, _stream(seed, base)))
    low, high = (float(v) for v in _interval(boot))
    runs = [int(scores[x].shape[0]), int(scores[base].shape[0])]
    above = low > 0 and min(runs) >= MIN_RUNS
    return {"x": x, "base": base, "gain": [point, low, high], "runs": runs, "settled_above_zero": above}


def gain_recovered(scores: dict[str, np.ndarray], method: str, memoryless: str, oracle: str, *,
                   reps: int = 2000, seed: int = 0) -> dict:
    """(IQM(method) - IQM(memoryless)) / (IQM(oracle) - IQM(memoryless)) as [point, low, high]:
    the share of the oracle's gain a method recovers (1: all of it, 0: none, below 0: worse than
    the memoryless policy). The three resampled on their own streams; replicates where the
    oracle gains nothing (denominator <= 0) are left out, and their share is reported: with the
    oracle's gain not settled above zero the ratio means little."""
    from rliable import metrics

    iqm = {m: float(metrics.aggregate_iqm(scores[m])) for m in (method, memoryless, oracle)}
    boot = {m: _iqm_samples(scores[m], reps, _stream(seed, m)) for m in (method, memoryless, oracle)}
    denominator = boot[oracle] - boot[memoryless]
    kept = denominator > 0
    ratio = (boot[method] - boot[memoryless])[kept] / denominator[kept]
    spread = iqm[oracle] - iqm[memoryless]
    point = (iqm[method] - iqm[memoryless]) / spread if spread > 0 else None
    low, high = ((float(v) for v in _interval(ratio)) if kept.any() else (None, None))
    return {"method": method, "memoryless": memoryless, "oracle": oracle, "recovered": [point, low, high],
            "replicates_without_oracle_gain": float(1 - kept.mean())}


def settled(low: float, high: float) -> str:
    """The verdict on P(X > Y)'s interval: X above, Y above, or not settled at this budget."""
    if low > 0.5:
        return "X above"
    if high < 0.5:
        return "Y above"
    return "inconclusive"


def performance_profiles(scores: dict[str, np.ndarray], *, reps: int = 2000, seed: int = 0) -> dict:
    """Per method: the share of its runs x cells above each of ``TAUS`` (rliable's score
    distribution), with 95 % bands."""
    from rliable import library

    out = {}
    for method, s in scores.items():
        rng = _stream(seed, "profile", method)
        share = library.score_distributions(s, TAUS)
        boot = (stratified_resample(s, reps, rng)[..., None] > TAUS).mean((1, 2))  # [reps, taus]
        low, high = _interval(boot)
        out[method] = {"share": [float(v) for v in share], "low": [float(v) for v in low],
                       "high": [float(v) for v in high]}
    return out


def reliable_stats(result: dict, *, metric: str = "MELV", reps: int = 2000, seed: int = 0) -> dict:
    """Everything above, per split: what ``pipeline.compare`` writes to ``reliable.json``."""
    out = {"metric": metric, "reps": reps, "seed": seed, "taus": [float(t) for t in TAUS], "splits": {}}
    for split in evaluated_splits(result):
        scores = score_matrices(result, split, metric)
        out["splits"][split] = {"aggregates": interval_estimates(scores, reps=reps, seed=seed),
                                "improvement": improvement(scores, reps=reps, seed=seed),
                                "profiles": performance_profiles(scores, reps=reps, seed=seed)}
    return out


def reliable_markdown(stats: dict, order: list[str]) -> str:
    """The IQM table (95 % intervals) per split, then P(X > Y) for the paper's and the project's pairs."""
    splits = list(stats["splits"])
    metric = stats["metric"]
    lines = [f"## {metric}: interquartile mean over runs x cells, stratified bootstrap 95 % "
             f"intervals ({stats['reps']} replicates; rliable)", "",
             "| method | runs | " + " | ".join(f"{s} IQM [95 % CI]" for s in splits) + " |",
             "|---|---|" + "---|" * len(splits)]
    for method in order:
        cells = [stats["splits"][s]["aggregates"].get(method) for s in splits]
        if not any(cells):
            continue
        runs = max(c["runs"] for c in cells if c)
        text = [f"{c['IQM'][0]:.3f} [{c['IQM'][1]:.3f}, {c['IQM'][2]:.3f}]" if c else "-" for c in cells]
        lines.append(f"| {method} | {runs} | " + " | ".join(text) + " |")
    lines += ["", f"## Probability of improvement P(X > Y) on {metric}, per cell over runs, "
              "averaged over cells [95 % CI]", "",
              "| X | Y | the claim (the paper's unless marked) | "
              + " | ".join(f"{s} P [95 % CI]" for s in splits) + " | "
              + " | ".join(f"{s} verdict" for s in splits) + " |",
              "|---|---|---|" + "---|" * (2 * len(splits))]
    pairs = {}
    for s in splits:
        for p in stats["splits"][s]["improvement"]:
            pairs.setdefault((p["x"], p["y"], p["claim"]), {})[s] = p
    for (x, y, claim), by_split in pairs.items():
        ps = [f"{by_split[s]['P'][0]:.2f} [{by_split[s]['P'][1]:.2f}, {by_split[s]['P'][2]:.2f}]"
              if s in by_split else "-" for s in splits]
        verdicts = [by_split[s]["verdict"] if s in by_split else "-" for s in splits]
        lines.append(f"| {x} | {y} | {claim} | " + " | ".join(ps) + " | " + " | ".join(verdicts) + " |")
    return "\n".join(lines) + "\n"
