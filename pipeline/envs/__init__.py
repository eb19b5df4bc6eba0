"""The env faces of the world: the batched TorchRL ``EnvBase``, the standard transform stack with
its residual-writer registry, and the gymnasium env.
"""
