"""Perception: camera frames (YUV422), the GRNN colour table, blobs, markers and the stick figure.

`vision` depends on nothing else of this project; `robotlib` and `station` build on it.
"""

from vision.errors import BadInput
from vision.stick_figure import StickFigure

__all__ = ["BadInput", "StickFigure"]
