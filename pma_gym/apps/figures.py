"""What the commands that write figures share: the range of PNG resolutions they accept."""

from __future__ import annotations

from typing import Any

DPI_RANGE = (50, 600)  # PNG resolution: 600 dpi is print quality, more only costs memory


def check_dpi(dpi: Any) -> int:
    """``dpi`` if it is an integer in ``DPI_RANGE``, else a ValueError naming it and the range."""
    if isinstance(dpi, bool) or not isinstance(dpi, int) or not DPI_RANGE[0] <= dpi <= DPI_RANGE[1]:
        raise ValueError(f"dpi = {dpi!r} is not allowed; it must be an integer in {list(DPI_RANGE)}")
    return dpi
