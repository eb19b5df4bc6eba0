"""Model-based baselines (FADM, GrBAL, ReBAL): learned dynamics, adaptation to the last M
transitions, and MPC with TorchRL's planners over the RAG residual."""
