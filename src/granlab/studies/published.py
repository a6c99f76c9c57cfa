"""The report's own results to set granlab's beside: Tables 13 and 14 (report 9.5.4), DEMP-3D and
PFC3D on the same mixtures, each in granlab's units under the summary.json key it compares with."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Quantity:
    key: str          # the summary.json result (flattened: studies/replicas.flat_results)
    label: str
    scale: float      # the report's unit in granlab's: value_granlab = value_report * scale


LWD = (Quantity("fill_height_m", "fill height after compaction (mm)", 1e-3),
       Quantity("solid_fraction.after_compaction", "solid fraction after compaction (%)", 1e-2),
       Quantity("delta_um", "Delta (um)", 1.0),
       Quantity("e_lwd_mpa", "E_LWD (MPa)", 1.0))
DCP = (Quantity("fill_height_m", "fill height after compaction (mm)", 1e-3),
       Quantity("solid_fraction.after_compaction", "solid fraction after compaction (%)", 1e-2),
       Quantity("initial_penetration_mm", "initial penetration (mm)", 1.0),
       Quantity("dpi_mm", "mean penetration per blow (mm)", 1.0))


@dataclass(frozen=True)
class Table:
    name: str
    test: str
    quantities: tuple[Quantity, ...]
    # column (moisture) -> code -> the quantities' values in the report's units, in order
    columns: dict[str, dict[str, tuple[float, ...]]]

    def values(self, column: str) -> dict[str, dict[str, float]]:
        """Each quantity's key -> {code: value in granlab's units} for one column."""
        if column not in self.columns:
            raise KeyError(column)
        return {q.key: {code: row[k] * q.scale for code, row in self.columns[column].items()}
                for k, q in enumerate(self.quantities)}


# report Table 13 (9.5.4.1): fill height mm, solid fraction %, Delta um, E_LWD MPa
TABLE13 = Table("Table 13", "lwd", LWD, {
    "dry": {"DEMP-3D": (176, 65.4, 137, 203), "PFC3D": (190, 60.1, 590, 47)},
    "5": {"DEMP-3D": (192, 60.3, 165, 168), "PFC3D": (202, 59.4, 667, 42)},
    "8": {"DEMP-3D": (176, 65.4, 250, 111), "PFC3D": (201, 59.5, 650, 43)},
})
# report Table 14 (9.5.4.2): fill height mm, solid fraction %, initial penetration mm, mean per blow mm
# as printed (at 12 % DEMP-3D's five blows, 29.4 24.9 29.9 17.5 9.3 mm, average 22.2, not 26.2)
TABLE14 = Table("Table 14", "dcp", DCP, {
    "dry": {"DEMP-3D": (603, 63.1, 45.4, 22.6), "PFC3D": (643, 59.5, 118.9, 31.1)},
    "6": {"DEMP-3D": (637, 61.3, 47.0, 29.3), "PFC3D": (645, 59.4, 87.5, 8.6)},
    "12": {"DEMP-3D": (637, 61.4, 40.2, 26.2), "PFC3D": (642, 59.4, 90.5, 11.7)},
})
TABLES = {"13": TABLE13, "14": TABLE14}
