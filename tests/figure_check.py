"""A saved figure is the figure of the run: same pixels as a fresh drawing of it."""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np


def assert_png_is_figure(png: Path, fig, dpi: int = 110) -> None:
    """The PNG at ``png`` shows exactly ``fig`` (drawn again here at ``dpi``).

    What the figure shows (its lines' data, labels) is asserted on the Figure object; this
    asserts that the file written is that figure, whole, and not another run's.
    """
    from matplotlib.image import imread

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    buf.seek(0)
    want, got = imread(buf), imread(str(png))
    assert got.shape == want.shape, (got.shape, want.shape)
    assert np.array_equal(got, want), f"{png}: differs from the figure in {np.sum(got != want)} values"
