"""The float32 output layer: bf16 hidden layers, float32 output under autocast; nn.Linear outside it."""

import torch
from torch import nn
from torchrl.modules import MLP

from modules.fp32_output import Float32Linear, keep_output_fp32
from pipeline.learn.precision import autocast


def _pair():
    torch.manual_seed(0)
    plain = MLP(in_features=7, out_features=3, num_cells=[32, 32], activation_class=nn.ReLU)
    kept = keep_output_fp32(MLP(in_features=7, out_features=3, num_cells=[32, 32], activation_class=nn.ReLU))
    kept.load_state_dict(plain.state_dict())  # the same keys: checkpoints load either way
    return plain, kept


def test_outside_autocast_it_is_nn_linear_exactly():
    plain, kept = _pair()
    assert isinstance(kept[-1], Float32Linear) and isinstance(kept[-1], nn.Linear)
    assert list(plain.state_dict()) == list(kept.state_dict())
    x = torch.randn(5, 7)
    assert torch.equal(plain(x), kept(x))


def test_under_bf16_autocast_the_hidden_layers_run_bf16_and_the_output_float32():
    plain, kept = _pair()
    seen = []
    kept[0].register_forward_hook(lambda m, i, o: seen.append(o.dtype))
    x = torch.randn(64, 7)
    with autocast("bf16"):
        out_plain, out_kept = plain(x), kept(x)
    assert seen == [torch.bfloat16]  # the first hidden layer's product is bf16
    assert out_plain.dtype == torch.bfloat16 and out_kept.dtype == torch.float32
    # bf16's 8-bit mantissa: the kept output is within a few per cent of float32's
    ref = kept(x)
    assert torch.allclose(out_kept, ref, rtol=0.05, atol=0.05)
    assert not torch.equal(out_kept, ref)  # the hidden layers did run at the lower precision
