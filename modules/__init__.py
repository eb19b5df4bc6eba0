"""Network roles, one per file: plain ``nn.Module`` cores wrapped as TensorDict modules."""

from modules.actor import ActorCore, DeterministicActor, make_actor
from modules.context_encoder import (
           ContextEncoder,
           kl_to_standard_normal,
           make_context_encoder,
           product_of_gaussians,
)
from modules.critics import make_qvalue, make_value
from modules.decision_transformer import DTPolicy, make_dt_module
from modules.extrinsics import Extrinsics, make_extrinsics
from modules.recognizer import Recognizer, make_recognizer

__all__ = ["ActorCore", "ContextEncoder", "DTPolicy", "DeterministicActor", "Extrinsics", "Recognizer",
           "kl_to_standard_normal", "make_actor", "make_context_encoder", "make_dt_module", "make_extrinsics",
           "make_qvalue",
           "make_recognizer", "make_value", "product_of_gaussians"]
