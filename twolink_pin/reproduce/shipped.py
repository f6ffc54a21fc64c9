"""The URDFs this project ships, and the code that generates them.

Run ``python -m twolink_pin.reproduce.shipped`` from the repository root to rewrite
``urdf/twolink.urdf`` and ``urdf/twolink_springs.urdf``; a test checks that the committed
files are exactly what this module generates.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from pathlib import Path

from .._atomic import write_text
from ..errors import URDFError
from ..model.parameters import Spring, TwoLinkParameters
from ..resources import urdf_path
from ..urdf_io.writer import twolink_urdf

#: The springs of ``twolink_springs.urdf`` and of the spring-attached runs of
#: ``twolink reproduce``: joint 1 preloaded (eq. 26) to hold link 1 upright, stiff enough
#: (k1 = 40 N m/rad > the 19.6 N m/rad of gravity's unstable stiffness there) that the
#: upright pose q = (pi/2, 0) is a stable equilibrium; joint 2 relaxed when straight.
PAPER_SPRINGS: tuple[Spring, Spring] = (Spring(40.0, math.pi / 2.0), Spring(15.0, 0.0))


def paper_urdf() -> str:
    """The paper's Section 5 arm as printed (I1 = I2 = 1 kg m^2), no springs."""
    return twolink_urdf(TwoLinkParameters.paper("printed"), name="twolink")


def paper_springs_urdf() -> str:
    """The same arm with :data:`PAPER_SPRINGS`."""
    return twolink_urdf(TwoLinkParameters.paper("printed"), springs=PAPER_SPRINGS, name="twolink_springs")


SHIPPED: dict[str, Callable[[], str]] = {
    "twolink.urdf": paper_urdf,
    "twolink_springs.urdf": paper_springs_urdf,
}


def shipped_urdf_path(name: str) -> Path:
    """Path of a shipped URDF, from the installed ``twolink_pin.resources`` (urdf/).

    Raises:
        URDFError: ``name`` is not one of :data:`SHIPPED`.
    """
    if name not in SHIPPED:
        raise URDFError(f"no shipped URDF {name!r}; expected one of {', '.join(SHIPPED)}", source=name)
    return urdf_path(name)


def write_all(folder: Path) -> list[Path]:
    """Write every shipped URDF into ``folder``; returns the paths written."""
    out = []
    for name, make in SHIPPED.items():
        path = folder / name
        write_text(path, make())
        out.append(path)
    return out


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path("urdf")
    for written in write_all(target):
        print(written)
