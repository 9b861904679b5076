"""Learning SV: datasets, the SVNet model, the embedding, training, checkpoints, evaluation."""

from .checkpoint import (
    CheckpointError,
    load_checkpoint,
    load_pretrained,
    save_checkpoint,
    save_embed_checkpoint,
)
from .dataset import Dataset, DatasetError, DatasetSpec, build_dataset, load_dataset
from .embed_model import EmbedModel
from .embed_net import EmbedArchitecture, EmbedNet
from .embed_train import EMBED, EmbedConfig, distil, train_embed
from .model import Architecture, SVNet
from .sv_model import SVModel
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
