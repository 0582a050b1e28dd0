"""Typed experiment configs (one dataclass per experiment family, one entry per Table-1 row)."""

from benchmarks.configs.table1 import (CYCLE_TIME_VARIANTS, FIXED_TEMPERATURE, PAPER_TABLE1, PROFILES, ROWS,
                                       TEMPERATURE_VARIANTS, VARIANTS, Profile, RowConfig, changes_from_base,
                                       get_profile, get_row, settings)

__all__ = ["CYCLE_TIME_VARIANTS", "FIXED_TEMPERATURE", "PAPER_TABLE1", "PROFILES", "ROWS", "TEMPERATURE_VARIANTS",
           "VARIANTS", "Profile", "RowConfig", "changes_from_base", "get_profile", "get_row", "settings"]
