# SPDX-License-Identifier: BSD-3-Clause
"""parakin: kinematics, screws, estimation and calibration of three-branch parallel
manipulators and the RSI six-DOF hand controller, from Python and NumPy (docs/python.md).

Lengths in the model's unit (the thesis's models are in inches), angles in radians; joint
arrays are branch-major, q[i, j] joint j of branch i; poses are 4x4 matrices T_0P (the
platform frame in the base frame F0). parakin.plot draws manipulators (matplotlib);
parakin.stream decodes hcd's UDP stream (standard library only, no compiled module).
"""

try:
    from ._parakin import *  # noqa: F401,F403
    from ._parakin import __version__  # noqa: F401
    _missing = None
except ImportError as error:  # parakin.stream works without the compiled module
    _missing = error


class CompiledModuleMissing(AttributeError):
    """A name of the compiled module asked for where it did not import (an AttributeError,
    so that `from parakin import stream` still finds the submodule)."""


def __getattr__(name):
    if _missing is not None and not name.startswith("__"):
        raise CompiledModuleMissing(f"parakin.{name} needs the compiled module parakin._parakin, which did not import "
                          f"({_missing}); build it with -DPARAKIN_PYTHON=ON or `pip install .`")
    raise AttributeError(f"module 'parakin' has no attribute {name!r}")
