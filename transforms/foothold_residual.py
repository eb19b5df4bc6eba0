"""FootholdResidual: the action moves the RAG's foot targets in Cartesian space (ablation).

``q* = IK(p_ref + a)`` (section IV-B, Foothold+MetaRL): ``a`` is (4 feet x 3) offsets
in metres, in each leg's abduction frame, bounded by ``bound``. The RAG (clock,
touch-downs, reference leg) is ``RAGResidual``'s; only the action's meaning differs.
"""

from __future__ import annotations

import numpy as np
import torch
from tensordict import TensorDictBase

from pipeline.world.command import compose_foothold
from transforms.rag_residual import RAGResidual


class FootholdResidual(RAGResidual):
    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        key = self.in_keys_inv[0]
        offsets = tensordict.get(key)
        flat = offsets.reshape(-1, 4, 3).numpy().astype(np.float64)
        q = np.stack([compose_foothold(gait.foot_targets(), d, self.bound, gait.robot)
                      for gait, d in zip(self._ensure_gaits(), flat)]).astype(np.float32)
        return tensordict.set(key, torch.from_numpy(q).reshape(offsets.shape))
