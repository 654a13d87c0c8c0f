"""Typed, field-naming access to one mapping of a robot profile (``place_skill.robot_profile``)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from estimators.yaml_input import short


class RobotProfileError(ValueError):
    """A robot profile is missing or invalid; the message names the file and the field."""


class Section:
    """Typed access to one mapping of the profile; every error names file and field."""

    def __init__(self, doc, where: str, path: str, known: set[str]):
        self.where, self.path = where, path
        if not isinstance(doc, Mapping):
            self.fail("", "must be a mapping")
        extra = sorted(set(doc) - known)
        if extra:
            raise RobotProfileError(f"{where}: unknown field(s) {[self._name(e) for e in extra]}; known: {sorted(known)}")
        self.doc = doc

    def _name(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path and key else (self.path or key)

    def fail(self, key: str, what: str):
        raise RobotProfileError(f"{self.where}: field '{self._name(key)}' {what}")

    def get(self, key: str, default=...):
        if key not in self.doc:
            if default is ...:
                self.fail(key, "is missing")
            return default
        return self.doc[key]

    def text(self, key: str, default=...) -> str:
        v = self.get(key, default)
        if not isinstance(v, str) or not v.strip():
            self.fail(key, f"must be a non-empty string, got {short(v)}")
        return v.strip()

    def number(self, key: str, lo: float, hi: float, default=...) -> float:
        v = self.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int | float) or not np.isfinite(v) or not lo <= v <= hi:
            self.fail(key, f"must be a number in [{lo}, {hi}], got {short(v)}")
        return float(v)

    def numbers(self, key: str, n: int | None, lo: float = -1e3, hi: float = 1e3, default=...) -> tuple[float, ...]:
        v = self.get(key, default)
        if not isinstance(v, list | tuple) or (n is not None and len(v) != n) or not all(
            isinstance(x, int | float) and not isinstance(x, bool) and np.isfinite(x) and lo <= x <= hi for x in v
        ):
            self.fail(key, f"must be {n or 'a list of'} number(s) in [{lo}, {hi}], got {short(v)}")
        return tuple(float(x) for x in v)

    def names(self, key: str, n: int | None = None, default=...) -> tuple[str, ...]:
        v = self.get(key, default)
        if not isinstance(v, list | tuple) or (n is not None and len(v) != n) or not all(isinstance(x, str) and x for x in v):
            self.fail(key, f"must be a list of {n or ''} names, got {short(v)}")
        return tuple(v)

    def section(self, key: str, known: set[str], default=...) -> Section:
        return Section(self.get(key, default), self.where, self._name(key), known)
