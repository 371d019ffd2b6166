"""The true system: MuJoCo stepped with the commanded torques, the encoder model, the
owner of MuJoCo's callbacks that inject the faults, and the ground truth."""

from anat_mj.plant.encoders import EncoderConfig
from anat_mj.plant.plant import Plant, PlantStateError, PlantTruth

__all__ = ["EncoderConfig", "Plant", "PlantStateError", "PlantTruth"]
