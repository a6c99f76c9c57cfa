"""The test chains granlab knows, by name: importing the chain modules registers their stages."""

from __future__ import annotations

from . import dcp, lwd
from .stages import STAGES

CHAINS: dict[str, list[str]] = {"lwd": lwd.CHAIN, "dcp": dcp.CHAIN}
SUMMARIES = {"lwd": lwd.summary, "dcp": dcp.summary}

__all__ = ["CHAINS", "STAGES", "SUMMARIES"]
