"""Warnings raised deep inside sv-planning name the user's line."""

import os
import sys
import warnings
from pathlib import Path

from sv_planning import _warn


def _inside(source: str, name: str):
    """A function ``name`` whose code counts as sv-planning's (its file is in the package)."""
    scope = {"_warn": _warn}
    exec(compile(source, os.path.join(_warn.PACKAGE, "nested_for_test.py"), "exec"), scope)
    return scope[name]


def _caught(call) -> tuple[warnings.WarningMessage, int]:
    """The one warning ``call()`` raises, and the line of this module that called it."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        line = sys._getframe().f_lineno + 1
        call()
    (w,) = caught
    return w, line


def test_a_warning_names_the_first_line_outside_the_package_whatever_the_depth():
    deep = _inside(
        "def inner():\n    _warn.warn('deep', RuntimeWarning)\n"
        "def middle():\n    inner()\n"
        "def outer():\n    middle()\n",
        "outer",
    )
    shallow = _inside("def one():\n    _warn.warn('shallow')\n", "one")
    for call, category, text in ((deep, RuntimeWarning, "deep"), (shallow, UserWarning, "shallow")):
        w, line = _caught(call)
        assert (Path(w.filename), w.lineno) == (Path(__file__), line)
        assert w.category is category and str(w.message) == text


def test_frames_of_other_code_between_the_packages_do_not_stop_the_walk():
    # a wrapper from another library (a decorator, a test tool's trampoline) between two of
    # sv-planning's frames: the warning still names the line that called sv-planning
    inner = _inside("def inner():\n    _warn.warn('wrapped')\n", "inner")

    def wrapper():  # this file is outside the package
        inner()

    outer = _inside("def outer(f):\n    f()\n", "outer")

    def call():
        outer(wrapper)

    w, _ = _caught(call)
    assert (Path(w.filename), w.lineno) == (Path(__file__), call.__code__.co_firstlineno + 1)


def test_warn_called_from_outside_names_its_own_caller():
    def call():
        _warn.warn("direct")

    w, _ = _caught(call)
    assert (Path(w.filename), w.lineno) == (Path(__file__), call.__code__.co_firstlineno + 1)
    assert w.category is UserWarning
    # stacklevel() counts sv-planning's frames above its caller: none here
    assert _warn.stacklevel() == 1
