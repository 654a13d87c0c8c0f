"""Reading user YAML safely: no aliases (a "billion laughs" file would expand without bound), a size
cap, and error messages that never echo unbounded input. Shared by every room that reads YAML
(sensor profiles here, robot profiles in place_skill, object files in sim_harness)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import yaml

MAX_BYTES = 1_000_000


class YamlInputError(ValueError):
    """The file is missing, too large, not YAML, uses aliases, or is not a mapping."""


class _NoAliasLoader(yaml.SafeLoader):
    """SafeLoader that refuses anchors/aliases instead of expanding them."""

    def compose_node(self, parent, index):  # noqa: D401 - yaml API
        if self.check_event(yaml.AliasEvent):
            ev = self.peek_event()
            raise yaml.composer.ComposerError(None, None, "aliases are not allowed in this file", ev.start_mark)
        return super().compose_node(parent, index)


def short(value, limit: int = 60) -> str:
    """repr(value) cut to ``limit`` characters, for error messages about user input."""
    r = repr(value)
    return r if len(r) <= limit else r[: limit - 3] + "..."


def parse_yaml_mapping(text: str, where: str) -> Mapping:
    if len(text) > MAX_BYTES:
        raise YamlInputError(f"{where}: file larger than {MAX_BYTES} bytes")
    try:
        doc = yaml.load(text, Loader=_NoAliasLoader)  # noqa: S506 - SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or type(exc).__name__
        raise YamlInputError(f"{where}: not valid YAML{at}: {problem}") from None
    if not isinstance(doc, Mapping):
        raise YamlInputError(f"{where}: expected a mapping at the top level, got {type(doc).__name__}")
    return doc


def load_yaml_mapping(path: str | Path) -> Mapping:
    """Parse a YAML file whose top level is a mapping. Raises YamlInputError."""
    p = Path(path)
    if not p.is_file():
        raise YamlInputError(f"{p}: no such file")
    if p.stat().st_size > MAX_BYTES:
        raise YamlInputError(f"{p}: file larger than {MAX_BYTES} bytes")
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise YamlInputError(f"{p}: cannot be read ({type(exc).__name__})") from None
    return parse_yaml_mapping(text, str(p))
