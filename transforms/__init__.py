"""Environment transforms, one per file, each swappable in a recipe."""

from transforms.fault_injection import FaultInjection
from transforms.foothold_residual import FootholdResidual
from transforms.observation_noise import TABLE_III_STD, ObservationNoise
from transforms.rag_residual import RAGResidual
from transforms.round_context import RoundContext
from transforms.standing_residual import StandingResidual

__all__ = ["FaultInjection", "FootholdResidual", "ObservationNoise", "RAGResidual", "RoundContext",
           "StandingResidual",
           "TABLE_III_STD"]
