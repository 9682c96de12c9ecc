"""mpmplan: kinematics, dynamics and trajectory planning of a mobile parallel manipulator.

A Delta-like 3-RRPaR robot on a two-wheeled differential-drive base. Joint order everywhere:
q = [thL, thR, th1, th2, th3] (radians); SI units. The functions are thin bindings of the C++
library (the same code as the ``mpm`` command line); see docs/python.md.
"""
from ._core import InputError, Model, default_model, load_model

__all__ = ["InputError", "Model", "default_model", "load_model"]
__version__ = "0.1.0"
