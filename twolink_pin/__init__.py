"""twolink-pin: robot arms with torsion springs on their joints, on Pinocchio.

Start with :func:`load_arm` (a URDF path or text, :class:`TwoLinkParameters`, or
``"erd:NAME"``), then use the :class:`Arm`'s dynamics and energies.
"""

from ._source_checkout import extend_path_in_checkout

# Installed, ``twolink_pin.viz`` and ``twolink_pin.benchmarks`` come from the top-level
# viz/ and benchmarks/ folders (pyproject maps them); run from a source checkout, the
# same folders are found through this package's search path.
__path__ = extend_path_in_checkout(__path__)

from .arm import Arm  # noqa: E402
from .batch import BatchTrajectory, simulate_batch
from .energy import Energy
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
from .loading import load_arm
from .parameters import INERTIA_READINGS, Spring, TwoLinkParameters
from .simulation import simulate
from .trajectory import Trajectory, TrajectoryMetadata

__version__ = "0.1.0"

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
    "simulate_batch",
]
