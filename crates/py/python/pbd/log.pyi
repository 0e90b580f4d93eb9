"""The controller's MCAP logs as numpy arrays."""

from typing import Any

__all__ = ["read_mcap"]

def read_mcap(path: str, allow_truncated: bool = False) -> dict[str, dict[str, Any]]:
    """`{topic: {field: array}}` of the `/pbd/...` channels of a `pbd-ctrl` log (the standard ROS 2
    channels are skipped; `allow_truncated`: read what a killed run left)."""
