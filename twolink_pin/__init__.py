"""twolink-pin: robot arms with torsion springs on their joints, on Pinocchio.

Start with :func:`load_arm` (a URDF path or text, :class:`TwoLinkParameters`, or
``"erd:NAME"``), then use the :class:`Arm`'s dynamics and energies.
"""

from importlib.metadata import PackageNotFoundError, version

from .errors import (
    ParameterError,
    PhysicsWarning,
    SimulationError,
    StateError,
    TrajectoryFileError,
    TwoLinkError,
    TwoLinkWarning,
    URDFError,
    URDFWarning,
)
from .model.arm import Arm
from .model.energy import Energy
from .model.parameters import INERTIA_READINGS, Spring, TwoLinkParameters
from .simulation.batch import BatchTrajectory, simulate_batch
from .simulation.motion import simulate
from .simulation.trajectory import Trajectory, TrajectoryMetadata
from .urdf_io.loading import load_arm

try:  # one version, pyproject.toml's, read from the installed metadata
    __version__ = version("twolink-pin")
except PackageNotFoundError:  # imported from a folder that was never installed
    __version__ = "0+unknown"

__all__ = [
    "INERTIA_READINGS",
    "Arm",
    "BatchTrajectory",
    "Energy",
    "ParameterError",
    "PhysicsWarning",
    "SimulationError",
    "Spring",
    "StateError",
    "Trajectory",
    "TrajectoryFileError",
    "TrajectoryMetadata",
    "TwoLinkError",
    "TwoLinkParameters",
    "TwoLinkWarning",
    "URDFError",
    "URDFWarning",
    "__version__",
    "load_arm",
    "simulate",
    "simulate_batch",
]
