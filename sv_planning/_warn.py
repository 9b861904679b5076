"""Warnings attributed to the user's line, however deep inside sv-planning they are raised.

``warnings.warn(..., stacklevel=N)`` names the right line for one call path only: a
checkpoint whose robot changed warns from ``check_robot`` whether the user called
``SVModel.load`` (two frames up) or ``load_pretrained`` (three). :func:`warn` names the
frame that called into sv-planning: the one above the outermost frame of this package on
the stack, so that frames of other libraries between the package's own (a decorator's
wrapper, a test tool's trampoline) do not stop it short.
"""

from __future__ import annotations

import os
import sys
import warnings

#: Frames whose code lives under this folder are sv-planning's own.
PACKAGE = os.path.dirname(os.path.abspath(__file__)) + os.sep


def stacklevel() -> int:
    """The ``stacklevel`` at which the caller's warning names the frame that called sv-planning.

    Counted as :func:`warnings.warn` counts from the caller: 1 is the caller itself, which
    is what a caller outside the package gets.
    """
    frame = sys._getframe(1)  # the function that warns: stacklevel 1
    level = outermost = 0
    while frame is not None:
        level += 1
        if frame.f_code.co_filename.startswith(PACKAGE):
            outermost = level
        frame = frame.f_back
    return min(outermost + 1, level)  # the frame above it, or the bottom one (a CLI run)


def warn(message: str, category: type[Warning] = UserWarning) -> None:
    """``warnings.warn(message, category)`` attributed to the frame that called sv-planning."""
    warnings.warn(message, category, stacklevel=stacklevel())
