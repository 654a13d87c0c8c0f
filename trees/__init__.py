"""Subtree factories built from place_skill behaviours."""

from trees.place_by_touch import create_place_by_touch

__all__ = ["create_place_by_touch"]
