"""The offline page's time cursor is the only red on its plots: no line shares its colour,
whatever energy terms a run has."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from twolink_pin import Spring, TwoLinkParameters, load_arm, simulate
from twolink_pin.viz.html import CURSOR_COLOUR, plot_data

CSS = (Path(__file__).resolve().parents[1] / "viz" / "page.css").read_text()


def _rgb(colour: str) -> np.ndarray:
    digits = colour.lstrip("#")
    if len(digits) == 3:
        digits = "".join(d * 2 for d in digits)
    return np.array([int(digits[i:i + 2], 16) for i in (0, 2, 4)], dtype=float)


def test_no_plotted_line_has_the_cursors_colour() -> None:
    assert re.search(r"svg \.cursor \{ stroke: (#[0-9a-f]+);", CSS).group(1) == CURSOR_COLOUR
    cursor = _rgb(CURSOR_COLOUR)
    arm = load_arm(TwoLinkParameters.paper(), springs=[Spring(40.0, np.pi / 2), Spring(15.0)])
    for run in (simulate(arm, [1.0, 0.5], [0, 0], 0.5, samples=11),
                simulate(load_arm("erd:ur5"), np.zeros(6), np.zeros(6), 0.1, samples=5)):
        for plot in plot_data(run)["plots"]:
            colours = [s["colour"] for s in plot["series"]]
            assert len(set(colours)) == len(colours), plot["title"]  # each line its own
            for colour in colours:  # and none near the cursor's red
                assert np.linalg.norm(_rgb(colour) - cursor) > 120, (plot["title"], colour)
