"""Package attributes imported on first use (PEP 562), so that ``ttvs pinyin`` or ``--help``
do not pay for OpenCV, SciPy or PyAV.

A package ``__init__`` lists where each public name lives and hands the lookup to
:func:`lazy_attributes`; ``from ttvs.render import Renderer`` and ``render.Renderer`` work as
before and import ``ttvs.render.renderer`` at that moment.

>>> import types, sys
>>> pkg = types.ModuleType("demo_pkg")
>>> pkg.__getattr__ = lazy_attributes("demo_pkg", {"sqrt": "math"}, absolute=True)
>>> sys.modules["demo_pkg"] = pkg
>>> pkg.sqrt(9.0), "sqrt" in vars(pkg)
(3.0, True)
>>> del sys.modules["demo_pkg"]
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["lazy_attributes"]


def lazy_attributes(
    package: str, where: Mapping[str, str], *, absolute: bool = False
) -> Callable[[str], Any]:
    """A module-level ``__getattr__`` for ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    where : mapping of str to str
        Public name -> the submodule defining it (``"renderer"`` for ``package.renderer``; with
        ``absolute``, a full module name). A public name must not also be a submodule's name:
        importing that submodule would set the package attribute to the module.
    absolute : bool
        The submodule names are full module names.

    Returns
    -------
    callable
        ``__getattr__(name)``: imports the submodule, caches the value on the package, returns
        it; :class:`AttributeError` for other names.
    """
    table = dict(where)

    def __getattr__(name: str) -> Any:
        sub = table.get(name)
        if sub is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = importlib.import_module(sub if absolute else f"{package}.{sub}")
        value = getattr(module, name)
        setattr(sys.modules[package], name, value)
        return value

    return __getattr__
