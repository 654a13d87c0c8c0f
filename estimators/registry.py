"""Estimators by name. Built in: tactile, tactile_ft, ft, pca, hough, mocap. Third-party packages
add theirs through the entry-point group ``place_by_touch.estimators``: an entry
``name = "pkg.module:factory"`` whose factory(**kwargs) returns an
:class:`~estimators.base.Estimator`."""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import entry_points

from estimators.base import Estimator

ENTRY_POINT_GROUP = "place_by_touch.estimators"


def _network(variant: str) -> Callable[..., Estimator]:
    def make(**kw) -> Estimator:
        from estimators.learned import NetworkEstimator

        return NetworkEstimator(variant, **kw)

    return make


def _pca(**kw) -> Estimator:
    from estimators.linefit import PCAEstimator

    return PCAEstimator(**kw)


def _hough(**kw) -> Estimator:
    from estimators.linefit import HoughEstimator

    return HoughEstimator(**kw)


def _mocap(**kw) -> Estimator:
    from estimators.mocap import MocapEstimator

    return MocapEstimator(**kw)


BUILTIN: dict[str, Callable[..., Estimator]] = {
    "tactile": _network("tactile"),
    "tactile_ft": _network("tactile_ft"),
    "ft": _network("ft"),
    "pca": _pca,
    "hough": _hough,
    "mocap": _mocap,
}
_registered: dict[str, Callable[..., Estimator]] = {}


class UnknownEstimatorError(KeyError):
    def __str__(self) -> str:
        return str(self.args[0])


def register(name: str, factory: Callable[..., Estimator]) -> None:
    """Register an estimator factory at run time (entry points do this without code)."""
    if not name or not isinstance(name, str):
        raise ValueError("estimator name must be a non-empty string")
    _registered[name] = factory


def _plugins() -> dict[str, object]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available() -> list[str]:
    """Every name create() accepts (scans the installed packages' entry points: ~30-70 ms)."""
    return sorted({*BUILTIN, *_registered, *_plugins()})


def is_available(name: str) -> bool:
    """Whether create() accepts ``name``; the entry points are scanned only for a name that is
    neither built in nor registered (the skill checks its estimator parameter on every run)."""
    return isinstance(name, str) and (name in BUILTIN or name in _registered or name in _plugins())


def create(name: str, **kwargs) -> Estimator:
    """Build the estimator called ``name``. Raises UnknownEstimatorError listing the known names."""
    if name in _registered:
        return _registered[name](**kwargs)
    if name in BUILTIN:
        return BUILTIN[name](**kwargs)
    plugins = _plugins()
    if name in plugins:
        return plugins[name].load()(**kwargs)
    raise UnknownEstimatorError(f"unknown estimator {name!r}; available: {', '.join(available())}")
