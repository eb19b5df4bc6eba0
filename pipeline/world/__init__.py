"""The torch-free world: robot specs, the PyBullet sim, gait math (RAG, IK), faults and curriculum,
rewards, noise tables, the command filter and the TensorDict key names. Imports numpy, pybullet
and scipy only, so the deploy loop and the bare benchmark share it with the env.
"""
