"""Edits of the paper's URDF as the writer writes it, shared by the URDF tests and the
hostile-input corpus: swap one piece of text, add Gazebo blocks, make joint2 revolute."""

from __future__ import annotations

import functools

#: The end of joint2 in the written URDF, where children of the joint can be added.
JOINT2_END = '<axis xyz="0.0 0.0 1.0" />\n  </joint>\n  <joint name="tip_joint"'


@functools.cache
def paper() -> str:
    """The paper's two-link arm as the URDF writer writes it (written on first use)."""
    from twolink_pin import TwoLinkParameters
    from twolink_pin.urdf_io.writer import twolink_urdf

    return twolink_urdf(TwoLinkParameters.paper("printed"))


def swap(old: str, new: str, text: str | None = None) -> str:
    """``text`` (default: :func:`paper`) with the first ``old`` replaced by ``new``; ``old`` must be there."""
    text = paper() if text is None else text
    assert old in text, old
    return text.replace(old, new, 1)


def gazebo(*blocks: str) -> str:
    """The paper's URDF with ``blocks`` added before ``</robot>``."""
    return swap("</robot>", "".join(blocks) + "</robot>")


def revolute(lower: str, upper: str) -> str:
    """The paper's URDF with joint2 revolute, limited to [``lower``, ``upper``] (as written)."""
    text = swap('<joint name="joint2" type="continuous">', '<joint name="joint2" type="revolute">')
    return swap(JOINT2_END, f'<axis xyz="0.0 0.0 1.0" />\n    <limit lower="{lower}" upper="{upper}" effort="1" '
                            'velocity="1"/>\n  </joint>\n  <joint name="tip_joint"', text)
