"""A small name -> implementation registry (engines, exporters, interpolators).

>>> shapes = Registry("shape")
>>> @shapes.register("square")
... def square(x):
...     return x * x
>>> shapes.get("square")(3)
9
>>> shapes.names()
('square',)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

from ttvs.errors import UsageError

T = TypeVar("T")


class Registry(Generic[T]):
    """Maps names to implementations; the CLI reads its choices from :meth:`names`."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._items: dict[str, T] = {}

    def register(self, name: str) -> Callable[[T], T]:
        """Decorator registering ``obj`` under ``name``."""

        def deco(obj: T) -> T:
            self._items[name] = obj
            return obj

        return deco

    def add(self, name: str, obj: T) -> None:
        """Register ``obj`` under ``name`` (non-decorator form)."""
        self._items[name] = obj

    def get(self, name: str) -> T:
        """The implementation called ``name``; :class:`UsageError` naming the choices if unknown."""
        try:
            return self._items[name]
        except KeyError:
            choices = ", ".join(sorted(self._items))
            raise UsageError(f"unknown {self.kind} {name!r}; choose one of: {choices}") from None

    def names(self) -> tuple[str, ...]:
        """Registered names in registration order."""
        return tuple(self._items)

    def __contains__(self, name: object) -> bool:
        return name in self._items
