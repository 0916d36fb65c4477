"""``run.yaml`` without importing PyYAML: a block-style emitter for plain data.

``saq sweep --engine ideal`` must start fast (issue: "import only what the ideal engine
needs"); importing PyYAML costs about 12 ms, a quarter of a passive 40-frequency sweep.
Run records are plain data -- dicts with string keys, lists, str, int, float, bool,
None -- so this emitter covers exactly that and refuses anything else.  Its output is
read back identically by ``yaml.safe_load`` (YAML 1.1 resolver: floats always carry a
'.' and a signed exponent; a string is plain only if it is a name that cannot read
as a number, boolean or null, else double-quoted with JSON escapes, which YAML
double-quoted scalars accept); ``tests/test_runyaml.py`` checks the round trip.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

__all__ = ["dump_yaml"]


_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-/]*\Z")
# words YAML 1.1 would read as booleans or null when unquoted
_RESERVED = {"y", "n", "yes", "no", "on", "off", "true", "false", "null"}


def _string(text: str) -> str:
    """Plain when it cannot be read as anything but this string, else double-quoted."""
    if _PLAIN.match(text) and text.lower() not in _RESERVED:
        return text
    return json.dumps(text, ensure_ascii=False)


def _float(x: float) -> str:
    if math.isnan(x):
        return ".nan"
    if math.isinf(x):
        return ".inf" if x > 0 else "-.inf"
    text = repr(x)
    mantissa, e, exponent = text.partition("e")
    if "." not in mantissa:
        mantissa += ".0"  # YAML 1.1 floats need the dot: 1e-06 would load as a string
    return mantissa + (e + exponent if e else "")


def _scalar(value: Any, where: str) -> str:
    if value is None:
        return "null"
    if value is True:
        return "true"
    if value is False:
        return "false"
    if isinstance(value, int):
        return str(int(value))
    if isinstance(value, float):
        return _float(float(value))
    if isinstance(value, str):
        return _string(value)
    raise TypeError(f"{where}: cannot write {type(value).__name__} to run.yaml")


def _lines(value: Any, indent: int, where: str) -> list[str]:
    pad = "  " * indent
    if isinstance(value, dict):
        if not value:
            return [pad + "{}"]
        out = []
        for key, item in value.items():
            if not isinstance(key, str):
                raise TypeError(f"{where}: keys must be strings (got {key!r})")
            head = f"{pad}{_string(key)}:"
            if isinstance(item, (dict, list, tuple)) and item:
                out.append(head)
                out.extend(_lines(item, indent + 1, f"{where}.{key}"))
            else:
                out.append(f"{head} {_inline(item, f'{where}.{key}')}")
        return out
    if isinstance(value, (list, tuple)):
        if not value:
            return [pad + "[]"]
        out = []
        for i, item in enumerate(value):
            if isinstance(item, (dict, list, tuple)) and item:
                sub = _lines(item, indent + 1, f"{where}[{i}]")
                out.append(f"{pad}- {sub[0].lstrip()}")
                out.extend(sub[1:])
            else:
                out.append(f"{pad}- {_inline(item, f'{where}[{i}]')}")
        return out
    return [pad + _scalar(value, where)]


def _inline(value: Any, where: str) -> str:
    if isinstance(value, dict):
        return "{}"
    if isinstance(value, (list, tuple)):
        return "[]"
    return _scalar(value, where)


def dump_yaml(document: dict[str, Any]) -> str:
    """Block-style YAML text of ``document`` (insertion order kept)."""
    if not isinstance(document, dict):
        raise TypeError("run.yaml: the document must be a mapping")
    return "\n".join(_lines(document, 0, "run")) + "\n"
