"""Figures for people: matplotlib off screen, saved as PNG bytes the same on every run."""

from __future__ import annotations

import io

__all__ = ["png_bytes", "pyplot"]


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def png_bytes(fig, title: str | None = None) -> bytes:
    """Lay out, title and save `fig` as PNG (without the version stamp), then close it."""
    if title is not None:
        fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    pyplot().close(fig)
    return buf.getvalue()
