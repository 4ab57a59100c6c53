"""The workbook's "Yield" sheet (issue 28): the yield of an allocation to a yield target, per pose.

One row per pose of the verification Monte Carlo (``YieldAllocationResult.to_dict()["yield"]``):
the predicted yield, its 95 % interval, the robots simulated (and the importance-sampling pilot
runs), the method and the fast linear estimate; the note above the header states the target, the
laws, the assumptions (independent deviations), the cost beside the worst-case allocation's and
the statistical set's exact worst case. Read only through the result's ``to_dict()``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from robotol.core.io.excel.schema import Column
from robotol.core.io.excel.tables import Table

#: The sheet's name.
YIELD = "Yield"


def yield_table(doc: Mapping[str, Any], unit: str = "deg") -> Table | None:
    """The Yield sheet of an allocation document, None when it carries no ``"yield"`` block."""
    block = doc.get("yield")
    if not isinstance(block, Mapping):
        return None
    columns = [Column("pose", width=6), Column("predicted yield", width=16, number_format="0.000000"),
               Column("interval low", width=14, number_format="0.000000"),
               Column("interval high", width=14, number_format="0.000000"),
               Column("robots", width=11, number_format="#,##0"),
               Column("pilot robots", width=12, number_format="#,##0"), Column("method", width=20),
               Column("fast estimate", width=14, number_format="0.000000"),
               Column("largest distance", "length", 16, "0.0000")]
    rows = []
    for k, pose in enumerate(block.get("poses", []), start=1):
        low, high = pose["interval"]
        rows.append([k, pose["predicted"], low, high, pose["samples"], pose.get("pilot_samples", 0),
                     pose.get("method", ""), pose.get("fast_estimate"), pose.get("max_distance")])
    exact = block.get("exact_worst_case", {})
    note = (f"Allocation to a yield target {block.get('target')} ({block.get('distribution')}; deviations "
            f"independent): verdict {block.get('verdict')}; cost {doc.get('cost', 0):.6g} against the "
            f"worst-case allocation's {block.get('worst_case_cost', 0):.6g} "
            f"(saving {block.get('saving_percent', 0):.1f} %); "
            f"exact worst case of this set {exact.get('max_distance', 0):.6f} mm "
            f"({exact.get('beyond_r', 0):.6f} mm beyond r). The yield is a predicted fraction of robots, "
            "not a guarantee for one robot.")
    return Table(YIELD, columns, rows, note=note, angle_unit=unit)
