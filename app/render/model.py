"""Reading the document model: attribute or mapping access, in one place.

The renderer accepts :class:`app.document.Document` objects as well as plain
document dictionaries (what tests and tools build by hand).
"""

from __future__ import annotations

from typing import Any


def field(item: Any, name: str, default: Any = None) -> Any:
    """``item.name`` or ``item[name]``, ``default`` when absent or None."""
    if isinstance(item, dict):
        value = item.get(name, default)
    else:
        value = getattr(item, name, default)
    return default if value is None else value
