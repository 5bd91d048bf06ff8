"""twa_pin: joint-motion planning of functionally redundant robot tasks by the Twist
Decomposition Approach (L. Huo's thesis), on Pinocchio.

Conventions (see ``docs/conventions.md``): SI units, twists ``[v; ω]`` (Pinocchio order),
Jacobians of the tool frame in ``LOCAL_WORLD_ALIGNED``.
"""

from .errors import (
    DHTableError,
    FileFormatError,
    FrameNotFound,
    InputError,
    OutputExistsError,
    PathFileError,
    RobotNotFound,
    TwaPinError,
    UnreachablePoint,
    URDFError,
)
from .toolpath import ToolPath

__version__ = "0.1.0"

__all__ = [
    "DHTableError",
    "FileFormatError",
    "FrameNotFound",
    "InputError",
    "OutputExistsError",
    "PathFileError",
    "RobotNotFound",
    "ToolPath",
    "TwaPinError",
    "URDFError",
    "UnreachablePoint",
]
