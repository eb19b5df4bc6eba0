"""The critic forms of meta-SAC (``--critic NAME``): where the Q target bootstraps from, and how
many Q nets there are. One home for the names; ``pipeline/learn/meta_sac.py`` builds each.

Two factors (the critic study, ``results/critic-study``):

* **value net**: the Q target of eq. (4) reads a separate value net V through its Polyak
  target, and V regresses on the minimum of the Q nets minus the entropy term (eq. 5: the
  paper's form, PEARL's SAC v1), or there is no V and the target is the soft value of the next
  state from Polyak-averaged target Q nets (SAC v2, REDQ);
* **ensemble**: two Q nets, both in every minimum and the actor on their minimum (the twin), or
  ``num_critics`` Q nets with a random ``critic_subset`` of them, drawn afresh at each gradient
  step, in the target's minimum and the actor on their mean (REDQ, Chen et al. 2021).

In every form the Q loss reads z with its graph, so the critic trains the encoder (eq. 2), and
the actor, V and the targets read z detached.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.world.errors import ConfigError


@dataclass(frozen=True)
class CriticForm:
    name: str
    value_net: bool
    """The Q target reads V's target net (eq. 4); False: the target Q nets' soft value (SAC v2)."""
    ensemble: bool
    """``num_critics`` Q nets, a fresh random ``critic_subset`` in the target's minimum, the actor on
    their mean; False: the twin Q nets, both in every minimum."""
    description: str


CRITIC_FORMS = {form.name: form for form in (
    CriticForm("twin_v", value_net=True, ensemble=False,
               description="the paper's: twin Q, a value net V and its target net"),
    CriticForm("twin", value_net=False, ensemble=False,
               description="SAC v2: twin Q and their target nets, no V"),
    CriticForm("ensemble_v", value_net=True, ensemble=True,
               description="num_critics Q nets, a random critic_subset in V's target, V and its target net"),
    CriticForm("ensemble", value_net=False, ensemble=True,
               description="REDQ's: num_critics Q nets and their target nets, a random critic_subset in "
                           "the target, no V"),
)}
"""Name -> form; ``twin_v`` is the paper's."""

DEFAULT_CRITIC = "twin"
"""Meta-SAC's default form, chosen on validation numbers by the critic study (results/critic-study)."""

TWIN = 2
"""The twin forms' Q nets."""


def critic_form(name: str) -> CriticForm:
    if name not in CRITIC_FORMS:
        raise ConfigError(f"unknown critic {name!r}; valid choices: {', '.join(CRITIC_FORMS)}")
    return CRITIC_FORMS[name]


def critic_nets(name: str, num_critics: int, critic_subset: int) -> tuple[int, int]:
    """(Q nets, nets in the target's minimum) of a form: the twin's (2, 2) whatever the ensemble
    fields say, an ensemble's (num_critics, critic_subset)."""
    if critic_form(name).ensemble:
        return num_critics, critic_subset
    return TWIN, TWIN
