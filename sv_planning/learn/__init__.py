"""Learning SV: datasets, the SVNet model, training, checkpoints and evaluation."""

from .checkpoint import (
    CheckpointError,
    SVModel,
    load_checkpoint,
    load_pretrained,
    save_checkpoint,
)
from .dataset import Dataset, DatasetError, DatasetSpec, build_dataset, load_dataset
from .embed import (
    EMBED,
    EmbedArchitecture,
    EmbedConfig,
    EmbedModel,
    EmbedNet,
    distil,
    save_embed_checkpoint,
    train_embed,
)
from .model import Architecture, SVNet
from .train import DEFAULT, FAST, PAPER, TrainConfig, train

__all__ = [
    "DEFAULT",
    "EMBED",
    "FAST",
    "PAPER",
    "Architecture",
    "CheckpointError",
    "Dataset",
    "DatasetError",
    "DatasetSpec",
    "EmbedArchitecture",
    "EmbedConfig",
    "EmbedModel",
    "EmbedNet",
    "SVModel",
    "SVNet",
    "TrainConfig",
    "build_dataset",
    "distil",
    "load_checkpoint",
    "load_dataset",
    "load_pretrained",
    "save_checkpoint",
    "save_embed_checkpoint",
    "train",
    "train_embed",
]
