"""Typed experiment configs (one dataclass per experiment family, one entry per Table-1 row)."""

from benchmarks.configs.table1 import (CYCLE_TIME_VARIANTS, PAPER_TABLE1, PROFILES, ROWS, VARIANTS, Profile,
                                       RowConfig, get_profile, get_row)

__all__ = ["CYCLE_TIME_VARIANTS", "PAPER_TABLE1", "PROFILES", "ROWS", "VARIANTS", "Profile", "RowConfig",
           "get_profile", "get_row"]
