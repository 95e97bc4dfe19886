"""A registry takes the shipped classes, then other packages' entry points, and refuses an
entry point that is not a subclass of its base named as itself, or that takes a name twice."""
from __future__ import annotations

import pytest

from aiauv_description import plugins


class Base:
    name = ''


class A(Base):
    name = 'a'


class B(Base):
    name = 'b'


class EP:
    def __init__(self, name, obj):
        self.name, self.value, self._obj = name, f'pkg:{obj.__name__}', obj

    def load(self):
        return self._obj


@pytest.mark.parametrize('eps, ok', [
    ([EP('b', B)], True),
    ([EP('a', B)], False),          # a shipped name taken again
    ([EP('c', B)], False),          # registered under another name than its own
    ([EP('b', int)], False),        # not a subclass of the base
])
def test_entry_points_join_the_shipped_classes_or_are_refused(monkeypatch, eps, ok):
    monkeypatch.setattr(plugins, 'entry_points', lambda group: eps if group == 'g' else [])
    if ok:
        assert plugins.load_registry('g', (A,), Base, 'thing') == {'a': A, 'b': B}
    else:
        with pytest.raises(plugins.RegistryError, match=eps[0].value):
            plugins.load_registry('g', (A,), Base, 'thing')
