"""Registries filled from the project's own classes and other packages' entry points (the
law and estimator registries use it). No rclpy here."""
from __future__ import annotations

from importlib.metadata import entry_points
from typing import Dict, Iterable


class RegistryError(ValueError):
    """An unknown name, a name twice, or a pair a registry refuses; the message names them."""


def load_registry(group: str, shipped: Iterable[type], base: type, what: str
                  ) -> Dict[str, type]:
    """Name -> class: ``shipped``, then the entry points of ``group``, each a subclass of
    ``base`` whose ``name`` is its entry point's (RegistryError naming the entry point if
    not, or if the name is taken)."""
    out: Dict[str, type] = {c.name: c for c in shipped}
    for ep in entry_points(group=group):
        if ep.name in out:
            raise RegistryError(f'entry point {ep.value!r} of group {group}: {what} '
                                f'{ep.name!r} exists already')
        cls = ep.load()
        if not (isinstance(cls, type) and issubclass(cls, base)) or cls.name != ep.name:
            raise RegistryError(f'entry point {ep.name} = {ep.value}: not a {base.__name__} '
                                f'subclass named {ep.name!r}')
        out[ep.name] = cls
    return out
