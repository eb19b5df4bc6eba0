"""Learning: the agent's networks, per-task buffers, the loss registry (meta-SAC, REDQ), collection
for Algorithm 1, adaptation (Algorithm 2), checkpoints, logging and config validation.
"""
