"""Warnings attributed to the user's line, however deep inside sv-planning they are raised.

``warnings.warn(..., stacklevel=N)`` names the right line for one call path only: a
checkpoint whose robot changed warns from ``check_robot`` whether the user called
``SVModel.load`` (two frames up) or ``load_pretrained`` (three). :func:`warn` walks up
from its caller past every frame of this package and gives the first frame outside it,
or the outermost one when all are inside (the command line).
"""

from __future__ import annotations

import os
import sys
import warnings

#: Frames whose code lives under this folder are sv-planning's own.
PACKAGE = os.path.dirname(os.path.abspath(__file__)) + os.sep


def stacklevel() -> int:
    """The ``stacklevel`` at which the caller's warning names the first frame outside sv-planning.

    Counted as :func:`warnings.warn` counts from the caller: 1 is the caller itself.
    """
    frame = sys._getframe(1)  # the function that warns: stacklevel 1
    level = 1
    while frame.f_back is not None and frame.f_code.co_filename.startswith(PACKAGE):
        frame = frame.f_back
        level += 1
    return level


def warn(message: str, category: type[Warning] = UserWarning) -> None:
    """``warnings.warn(message, category)`` attributed to the first frame outside the package."""
    warnings.warn(message, category, stacklevel=stacklevel())
