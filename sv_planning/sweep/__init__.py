"""Swept-volume labels on a voxel grid."""

from .labeler import LABELER_VERSION, SweepStats, SweptVolumeLabeler, default_resolution

__all__ = ["LABELER_VERSION", "SweepStats", "SweptVolumeLabeler", "default_resolution"]
