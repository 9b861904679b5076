"""Learning SV: datasets, the SVNet model, training, checkpoints and evaluation."""

from .checkpoint import CheckpointError, SVModel, load_pretrained, save_checkpoint
from .dataset import Dataset, DatasetError, DatasetSpec, build_dataset, load_dataset
from .model import Architecture, SVNet
from .train import DEFAULT, FAST, PAPER, TrainConfig, train

__all__ = [
    "DEFAULT",
    "FAST",
    "PAPER",
    "Architecture",
    "CheckpointError",
    "Dataset",
    "DatasetError",
    "DatasetSpec",
    "SVModel",
    "SVNet",
    "TrainConfig",
    "build_dataset",
    "load_dataset",
    "load_pretrained",
    "save_checkpoint",
    "train",
]
