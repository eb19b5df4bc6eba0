"""The paper's claims about its methods, each judged on a comparison's statistics.

Each claim reads ``comparison.json["reliable"]`` (``pipeline.evaluation.reliable``) and the
score matrices of one split, and answers with our figure (an interval where there is one)
and one word: **holds**, **fails**, or **inconclusive** at this budget. The rules are fixed
here, before any re-run is read: a claim holds only where every interval it rests on says so,
fails where an interval says the opposite, and is inconclusive otherwise. A claim whose
methods are not in the comparison is left out.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pipeline.evaluation import reliable

HOLDS, FAILS, INCONCLUSIVE = "holds", "fails", "inconclusive"
MODEL_BASED_AND_DT = ("DT", "GrBAL", "FADM", "ReBAL")
RAG_ABLATIONS = ("Ref+MetaRL", "Ref+FullSAC", "Ref+PartSAC")
"""The paper's ablations (Section IV-B) that keep the RAG's joint-space reference, Foothold's
comparison set."""
HALF_BAND = (0.4, 0.6)
""""About half": the ratio REDQ / MetaRL of IQMs must lie inside this band for the claim to
hold, and outside it (the whole interval) for the claim to fail."""


@dataclass(frozen=True)
class Judged:
    figure: str
    verdict: str


@dataclass(frozen=True)
class Claim:
    text: str
    """The paper's claim (Section IV-B/C), in one line."""
    methods: tuple[str, ...]
    judge: Callable[[dict, dict], Judged]
    """(the split's reliable statistics, its score matrices) -> our figure and the verdict."""


def _pair(stats: dict, x: str, y: str) -> dict:
    found = [p for p in stats["improvement"] if (p["x"], p["y"]) == (x, y)]
    if found:
        return found[0]
    raise KeyError(f"no probability of improvement for {x} over {y}")


def _p_text(p: dict) -> str:
    return f"P({p['x']} > {p['y']}) = {p['P'][0]:.2f} [{p['P'][1]:.2f}, {p['P'][2]:.2f}]"


def _all_above(stats: dict, pairs: list[tuple[str, str]]) -> Judged:
    """Holds when every X is above its Y (P's interval above 0.5), fails when any Y is above."""
    found = [_pair(stats, x, y) for x, y in pairs]
    verdicts = [p["verdict"] for p in found]
    verdict = (HOLDS if all(v == "X above" for v in verdicts)
               else FAILS if any(v == "Y above" for v in verdicts) else INCONCLUSIVE)
    # The pair's own verdict is already inconclusive below MIN_RUNS; this names the reason,
    # which P = 1.00 [1.00, 1.00] from one run would otherwise hide.
    methods = dict.fromkeys(m for pair in pairs for m in pair)
    return _too_few_runs(stats, methods, Judged("; ".join(_p_text(p) for p in found), verdict))


def _too_few_runs(stats: dict, methods, judged: Judged) -> Judged:
    """``judged``, or inconclusive where one of ``methods`` has fewer than ``reliable.MIN_RUNS``
    runs (its IQM interval is then one seed's value, not an interval over seeds)."""
    thin = [m for m in methods if stats["aggregates"][m]["runs"] < reliable.MIN_RUNS]
    if not thin:
        return judged
    return Judged(f"{judged.figure} ({', '.join(thin)}: fewer than {reliable.MIN_RUNS} runs)", INCONCLUSIVE)


def _iqm(stats: dict, method: str) -> list[float]:
    return stats["aggregates"][method]["IQM"]


def _iqm_text(stats: dict, method: str) -> str:
    point, low, high = _iqm(stats, method)
    return f"{method} IQM {point:.3f} [{low:.3f}, {high:.3f}]"


def _ordering(stats: dict, scores: dict) -> Judged:
    return _all_above(stats, [("Ref+MetaRL", "Ref+FullSAC"), ("Ref+FullSAC", "Ref+PartSAC")])


def _noref_fails(stats: dict, scores: dict) -> Judged:
    """NoRef fails: its IQM interval lies below Ref-Only's (worse than the RAG with no learning)."""
    noref, baseline = _iqm(stats, "NoRef+MetaRL"), _iqm(stats, "Ref-Only")
    verdict = HOLDS if noref[2] < baseline[1] else FAILS if noref[1] > baseline[2] else INCONCLUSIVE
    figure = f"{_iqm_text(stats, 'NoRef+MetaRL')}; {_iqm_text(stats, 'Ref-Only')}"
    return _too_few_runs(stats, ("NoRef+MetaRL", "Ref-Only"), Judged(figure, verdict))


def _foothold_worst(stats: dict, scores: dict) -> Judged:
    """Foothold is the worst of the paper's ablations (Section IV-B) bar Ref-Only, the lower
    bound, and NoRef, which drops the RAG: its IQM interval below that of each of
    ``RAG_ABLATIONS`` in the comparison. The baselines of Section IV-C (REDQ, the model-based
    methods, DT) are not part of the claim, though some of them keep the RAG too."""
    others = [m for m in RAG_ABLATIONS if m in stats["aggregates"]]
    if not others:
        raise KeyError("none of the ablations that keep the RAG is in the comparison")
    foot = _iqm(stats, "Foothold+MetaRL")
    verdict = (HOLDS if all(foot[2] < _iqm(stats, m)[1] for m in others)
               else FAILS if any(foot[1] > _iqm(stats, m)[2] for m in others) else INCONCLUSIVE)
    weakest = min(others, key=lambda m: _iqm(stats, m)[0])
    return _too_few_runs(stats, ["Foothold+MetaRL", *others],
                         Judged(f"{_iqm_text(stats, 'Foothold+MetaRL')}; the weakest other "
                                f"ablation: {_iqm_text(stats, weakest)}", verdict))


def _redq_half(stats: dict, scores: dict) -> Judged:
    """REDQ about half of MetaRL: the ratio of IQMs, its interval from the two intervals'
    ends (conservative), against ``HALF_BAND``."""
    redq, meta = _iqm(stats, "REDQ"), _iqm(stats, "Ref+MetaRL")
    ratio, low, high = redq[0] / meta[0], redq[1] / meta[2], redq[2] / meta[1]
    lo_band, hi_band = HALF_BAND
    verdict = (HOLDS if lo_band <= low and high <= hi_band
               else FAILS if high < lo_band or low > hi_band else INCONCLUSIVE)
    return _too_few_runs(stats, ("REDQ", "Ref+MetaRL"),
                         Judged(f"REDQ / Ref+MetaRL IQM = {ratio:.2f} [{low:.2f}, {high:.2f}]", verdict))


def _model_based_poor(stats: dict, scores: dict) -> Judged:
    present = [m for m in MODEL_BASED_AND_DT if m in stats["aggregates"]]
    if not present:
        raise KeyError("no model-based method or DT in the comparison")
    return _all_above(stats, [("Ref+MetaRL", m) for m in present])


def _redq_wider(stats: dict, scores: dict) -> Judged:
    """REDQ wider over seeds than MetaRL: the ratio of the standard deviations over runs of
    each run's mean over cells, with the F distribution's 95 % interval (a bootstrap of a
    spread over 3-5 runs is degenerate: a resample of one run repeated has none)."""
    from scipy import stats as st

    redq, meta = scores["REDQ"].mean(1), scores["Ref+MetaRL"].mean(1)
    if min(len(redq), len(meta)) < reliable.MIN_RUNS:
        return Judged(f"fewer than {reliable.MIN_RUNS} runs", INCONCLUSIVE)
    variance = redq.var(ddof=1) / max(meta.var(ddof=1), 1e-12)
    dfn, dfd = len(redq) - 1, len(meta) - 1
    low, high = variance / st.f.ppf(0.975, dfn, dfd), variance / st.f.ppf(0.025, dfn, dfd)
    ratio, low, high = np.sqrt([variance, low, high])
    verdict = HOLDS if low > 1 else FAILS if high < 1 else INCONCLUSIVE
    return Judged(f"spread over runs (sd of run means) REDQ / Ref+MetaRL = {ratio:.2f} "
                  f"[{low:.2f}, {high:.2f}] ({len(redq)} and {len(meta)} runs)", verdict)


CLAIMS: tuple[Claim, ...] = (
    Claim("MetaRL above FullSAC above PartSAC (the ablation order)",
          ("Ref+MetaRL", "Ref+FullSAC", "Ref+PartSAC"), _ordering),
    Claim("NoRef fails (no reference: the robot does not walk)", ("NoRef+MetaRL", "Ref-Only"), _noref_fails),
    Claim("Foothold is the worst (of the ablations that keep the RAG)", ("Foothold+MetaRL",),
          _foothold_worst),
    Claim("REDQ reaches about half of MetaRL's MELV", ("REDQ", "Ref+MetaRL"), _redq_half),
    Claim("The model-based methods and DT are relatively poor", ("Ref+MetaRL",), _model_based_poor),
    Claim("REDQ is wider over seeds than MetaRL", ("REDQ", "Ref+MetaRL"), _redq_wider),
)


def judge_claims(result: dict, split: str = "test") -> list[dict]:
    """Every claim whose methods the comparison has, judged on ``split``."""
    stats = result["reliable"]["splits"][split]
    scores = reliable.score_matrices(result, split, result["reliable"]["metric"])
    out = []
    for claim in CLAIMS:
        if not all(m in stats["aggregates"] for m in claim.methods):
            continue
        try:
            judged = claim.judge(stats, scores)
        except KeyError:  # a pair the comparison lacks
            continue
        out.append({"claim": claim.text, "split": split, "figure": judged.figure, "verdict": judged.verdict})
    return out


def claims_markdown(judged: list[dict]) -> str:
    metric_note = "MELV on Fig. 3's cells; intervals: stratified bootstrap 95 % (rliable)"
    lines = [f"| the paper's claim | split | ours ({metric_note}) | verdict |", "|---|---|---|---|"]
    lines += [f"| {c['claim']} | {c['split']} | {c['figure']} | **{c['verdict']}** |" for c in judged]
    return "\n".join(lines) + "\n"
