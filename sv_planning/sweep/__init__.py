"""Swept-volume labels on a voxel grid."""

from .decompose import Decomposition, DecompositionError
from .labeler import LABELER_VERSION, SweepStats, SweptVolumeLabeler, default_resolution

__all__ = [
    "LABELER_VERSION",
    "Decomposition",
    "DecompositionError",
    "SweepStats",
    "SweptVolumeLabeler",
    "default_resolution",
]
