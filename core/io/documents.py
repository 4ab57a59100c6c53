"""What the workbook and CSV writers take as a result: the result itself, or its document.

Every result of core (a ``CheckResult``, ``AllocationResult``, ``FamilyResult``,
``WorkspaceResult``, ``AccuracyMap``, ...) gives its JSON document with
``to_dict()``; a document read back from a project file is that mapping
already. The writers read a result only through that document.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol, TypeAlias


class HasDocument(Protocol):
    """A result that gives its JSON document (``to_dict()``)."""

    def to_dict(self) -> dict[str, object]:
        """The result as plain JSON data."""
        ...


#: A result, or its document already.
ResultLike: TypeAlias = HasDocument | Mapping[str, object]
#: One check, several (a list or a tuple), each a result or its document.
ChecksLike: TypeAlias = ResultLike | list[ResultLike] | tuple[ResultLike, ...]
