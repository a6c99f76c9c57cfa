"""The test chains granlab knows, by name, and their stages: one explicit table, built from the
stages each chain module declares (nothing registers itself on import)."""

from __future__ import annotations

from granlab.chain import dcp, lwd
from granlab.chain.model import Stage

CHAIN_MODULES = (lwd, dcp)
CHAINS: dict[str, list[str]] = {m.TEST: m.CHAIN for m in CHAIN_MODULES}
SUMMARIES = {m.TEST: m.summary for m in CHAIN_MODULES}
STAGES: dict[str, Stage] = {s.name: s for m in CHAIN_MODULES for s in m.STAGES}
