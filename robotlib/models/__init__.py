"""The default trained artefacts (colour table, inverse models), kept as package data.

They are rebuilt from a seed by `make models` (`robotlib train all`); each file carries its
metadata (seed, provenance, training figures).
"""

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent
DEFAULT_COLOUR_TABLE = MODELS_DIR / "colour-table-default.npz"


def inverse_model_path(robot: str, arm: str = "right", workspace: str = "drawing") -> Path:
    """The default inverse models of a robot's arm, by canonical robot name; ``workspace`` is
    "drawing" (the thesis's, for the scripted figures) or "wide" (for recorded motion)."""
    suffix = "" if workspace == "drawing" else f"-{workspace}"
    return MODELS_DIR / f"inverse-{robot}-{arm}{suffix}.npz"
