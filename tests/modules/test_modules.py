"""Shapes and keys of every module, permutation invariance of z, the KL against a closed form."""

import math

import pytest
import torch
from tensordict import TensorDict

from modules import (
    ContextEncoder,
    Recognizer,
    kl_to_standard_normal,
    make_actor,
    make_context_encoder,
    make_qvalue,
    make_recognizer,
    make_value,
    product_of_gaussians,
)
from pipeline.learn.buffers import transition_dim

OBS, ACT, Z = 37, 12, 5


def test_actor_keys_shapes_and_bounds():
    actor = make_actor(OBS, Z, ACT, bound=0.3, hidden=(32, 32))
    td = actor(TensorDict({"observation_actor": torch.randn(7, OBS), "z": torch.randn(7, Z)}, [7]))
    assert td["action"].shape == (7, ACT)
    assert td["action"].abs().max() <= 0.3
    assert td["loc"].shape == (7, ACT) and (td["scale"] > 0).all()


def test_critics_keys_and_shapes():
    q = make_qvalue(OBS, ACT, Z, hidden=(32,))
    v = make_value(OBS, Z, hidden=(32,))
    td = TensorDict({"observation": torch.randn(5, OBS), "action": torch.randn(5, ACT),
                     "z": torch.randn(5, Z)}, [5])
    assert q(td)["state_action_value"].shape == (5, 1)
    assert v(td)["state_value"].shape == (5, 1)
    assert q.in_keys == ["observation", "action", "z"] and v.in_keys == ["observation", "z"]


def test_encoder_and_recognizer_modules():
    enc = make_context_encoder(transition_dim(), Z, hidden=(32,))
    td = enc(TensorDict({"context": torch.randn(4, 10, transition_dim())}, [4]))
    assert td["z_loc"].shape == (4, Z) and (td["z_var"] > 0).all()
    rec = make_recognizer(Z, hidden=(16,))
    assert rec(TensorDict({"z": torch.randn(3, Z)}, [3]))["leg_logits"].shape == (3, 4)
    assert Recognizer(Z, (8,))(torch.randn(2, Z)).shape == (2, 4)


def test_latent_is_permutation_invariant():
    torch.manual_seed(0)
    enc = ContextEncoder(transition_dim(), Z, hidden=(64, 64))
    context = torch.randn(2, 30, transition_dim())
    perm = torch.randperm(30)
    loc, var = enc(context)
    loc_p, var_p = enc(context[:, perm])
    assert torch.allclose(loc, loc_p, atol=1e-5) and torch.allclose(var, var_p, atol=1e-6)
    # ... but not invariant to the content: another context moves z.
    loc_o, _ = enc(torch.randn(2, 30, transition_dim()))
    assert not torch.allclose(loc, loc_o)


def test_normalized_delta_inputs_append_the_state_change_and_standardize_it():
    torch.manual_seed(0)
    enc = ContextEncoder(transition_dim(), Z, hidden=(16,), state_dim=OBS)
    context = torch.randn(400, transition_dim()) * torch.linspace(0.1, 30.0, transition_dim())
    context[:, 3] = 2.0  # a feature that never varies
    raw = enc.features(context)
    assert raw.shape == (400, transition_dim() + OBS)  # identity until fitted
    assert torch.allclose(raw[:, -OBS:], context[:, -OBS:] - context[:, :OBS])
    assert not bool(enc.normalization_fitted)
    enc.fit_normalization(context)
    features = enc.features(context)
    assert bool(enc.normalization_fitted) and float(enc.input_scale[3]) == 1.0
    assert features.mean(0).abs().max() < 1e-4
    spread = features.std(0)
    assert torch.allclose(spread[:3], torch.ones(3), atol=1e-3) and float(spread[3]) == 0.0
    assert torch.allclose(spread[-OBS:], torch.ones(OBS), atol=1e-3)  # s' - s too
    twin = ContextEncoder(transition_dim(), Z, hidden=(16,), state_dim=OBS)
    twin.load_state_dict(enc.state_dict())  # the statistics travel with the weights
    assert torch.equal(twin(context[None])[0], enc(context[None])[0])


def test_raw_inputs_have_no_statistics_to_fit():
    enc = ContextEncoder(transition_dim(), Z, hidden=(16,))
    assert "input_shift" not in enc.state_dict()
    with pytest.raises(ValueError, match="normalized_delta"):
        enc.fit_normalization(torch.randn(10, transition_dim()))


def test_product_of_gaussians_closed_form():
    loc = torch.tensor([[[1.0], [3.0]]])
    var = torch.tensor([[[1.0], [3.0]]])
    post_loc, post_var = product_of_gaussians(loc, var)
    # precisions 1 and 1/3: var = 1 / (4/3) = 0.75, mean = 0.75 * (1 + 1) = 1.5
    assert post_var.item() == pytest.approx(0.75) and post_loc.item() == pytest.approx(1.5)
    # more context shrinks the posterior
    _, var_more = product_of_gaussians(loc.repeat(1, 5, 1), var.repeat(1, 5, 1))
    assert var_more.item() < post_var.item()


def test_kl_matches_closed_form_and_torch():
    loc = torch.tensor([0.5, -1.0, 0.0])
    var = torch.tensor([0.25, 2.0, 1.0])
    hand = sum(0.5 * (v + m * m - 1 - math.log(v)) for m, v in zip(loc.tolist(), var.tolist()))
    assert kl_to_standard_normal(loc, var).item() == pytest.approx(hand, rel=1e-6)
    q = torch.distributions.Normal(loc, var.sqrt())
    p = torch.distributions.Normal(torch.zeros(3), torch.ones(3))
    assert kl_to_standard_normal(loc, var).item() == pytest.approx(
        torch.distributions.kl_divergence(q, p).sum().item(), rel=1e-6)
    assert kl_to_standard_normal(torch.zeros(5), torch.ones(5)).item() == pytest.approx(0.0)


def test_cores_export_to_onnx(tmp_path):
    import onnx
    enc = ContextEncoder(transition_dim(), Z, hidden=(16,))
    path = tmp_path / "enc.onnx"
    torch.onnx.export(enc, (torch.randn(1, 8, transition_dim()),), str(path),
                      input_names=["context"], output_names=["z_loc", "z_var"], dynamo=False)
    onnx.checker.check_model(onnx.load(str(path)))
