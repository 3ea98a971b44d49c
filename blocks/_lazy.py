"""Heavy packages imported on first use, not on import of the module that names them.

python-control pulls in scipy.signal, scipy.stats and matplotlib.pyplot (seconds at a
cold start), yet the fast engine and most commands never call it. A module that builds
python-control blocks writes ``from indindo.blocks._lazy import control as ct``: the
name is bound at once, the package is imported when an attribute is first read
(``ct.nlsys``), in whichever module reads it first.
"""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType

__all__ = ["lazy_import", "control"]


def lazy_import(name: str) -> ModuleType:
    """The module ``name``, imported when one of its attributes is first read.

    An already imported module is returned as it is. The module object is the one in
    ``sys.modules``, so a later plain ``import name`` anywhere gets the same object.
    """
    module = sys.modules.get(name)
    if module is not None:
        return module
    spec = importlib.util.find_spec(name)
    if spec is None:
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    loader = importlib.util.LazyLoader(spec.loader)
    spec.loader = loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    loader.exec_module(module)
    return module


#: python-control, imported on first use
control = lazy_import("control")
