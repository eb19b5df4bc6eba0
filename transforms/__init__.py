"""Environment transforms, one per file, each swappable in a recipe."""

from transforms.fault_injection import FaultInjection
from transforms.observation_noise import TABLE_III_STD, ObservationNoise
from transforms.rag_residual import RAGResidual

__all__ = ["FaultInjection", "ObservationNoise", "RAGResidual", "TABLE_III_STD"]
