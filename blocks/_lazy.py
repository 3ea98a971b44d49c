"""Heavy packages imported on first use, not on import of the module that names them.

python-control pulls in scipy.signal, scipy.stats and matplotlib.pyplot (seconds at a
cold start), yet the fast engine and most commands never call it. A module that builds
python-control blocks writes ``from indindo.blocks._lazy import control as ct``: the
name is bound at once, the package is imported when an attribute is first read
(``ct.nlsys``), in whichever module reads it first.
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType

__all__ = ["lazy_import", "control"]


class _OnFirstUse(ModuleType):
    """Stands for the module of its name until an attribute is read, then imports it.

    The stand-in is not in ``sys.modules``: the import is an ordinary one, so an import
    that fails or is interrupted (Ctrl-C during a slow first import) leaves nothing
    half-initialised behind, and the next read tries again.
    """

    def __getattr__(self, attr: str):
        module = importlib.import_module(self.__name__)
        # from now on every read finds the module's names here, without this method
        self.__dict__.update({k: v for k, v in vars(module).items()
                              if k not in ("__name__", "__spec__", "__loader__")})
        return getattr(module, attr)


def lazy_import(name: str) -> ModuleType:
    """A stand-in for the module ``name`` that imports it when an attribute is first read.

    ``name`` must be importable (checked at once, without importing it). A later plain
    ``import name`` anywhere gets the real module; the stand-in reads its names.
    """
    if importlib.util.find_spec(name) is None:
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    return _OnFirstUse(name)


#: python-control, imported on first use
control = lazy_import("control")
