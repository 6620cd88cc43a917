"""``rliable`` imported for this package, and its bootstrap made reproducible.

Two things stand between ``rliable`` 1.2 and a reproducible result here:

- ``rliable`` needs ``arch`` < 8, whose ``arch.univariate`` (imported by ``import arch``)
  calls pandas' private ``deprecate_kwarg(old, new)``; pandas >= 3 made the warning class
  its first argument, so the import fails. :func:`load` imports ``arch`` once with that
  decorator accepting the old call (it then warns with ``FutureWarning``), and restores
  pandas' own afterwards. Nothing of ``arch.univariate`` is used here.
- ``rliable``'s stratified bootstraps draw their indices from NumPy's global legacy
  generator (``np.random.choice``), not from the ``random_state`` they accept.
  :func:`seeded` sets that generator from an explicit seed for one call and restores the
  caller's state afterwards, so a result depends only on the seed and the caller's global
  stream is untouched.
"""

from __future__ import annotations

import contextlib
import inspect
from collections.abc import Iterator
from types import ModuleType
from typing import Any

import numpy as np

_MODULES: dict[str, ModuleType] = {}


def _import_arch() -> None:
    """``import arch`` with pandas' ``deprecate_kwarg`` accepting arch 7's ``(old, new)``."""
    try:
        import pandas.util._decorators as decorators
    except ImportError:  # no pandas: arch itself will say so
        import arch  # noqa: F401

        return
    original = decorators.deprecate_kwarg
    params = list(inspect.signature(original).parameters)
    if not params or params[0] != "klass":
        import arch  # noqa: F401

        return

    def compatible(*args: Any, **kwargs: Any) -> Any:
        if args and isinstance(args[0], str):  # the pre-3.0 call: (old_name, new_name, ...)
            return original(FutureWarning, *args, **kwargs)
        return original(*args, **kwargs)

    decorators.deprecate_kwarg = compatible
    try:
        import arch  # noqa: F401
    finally:
        decorators.deprecate_kwarg = original


def load() -> tuple[ModuleType, ModuleType, ModuleType]:
    """``(rliable.library, rliable.metrics, rliable.plot_utils)``; a clear ``ImportError``
    naming the extra when rliable is not installed."""
    if not _MODULES:
        try:
            import rliable  # noqa: F401
        except ImportError:
            raise ImportError(
                "aggregate statistics need rliable: pip install 'auv_gym[stats]'"
            ) from None
        _import_arch()
        from rliable import library, metrics

        _MODULES.update(library=library, metrics=metrics)
    return _MODULES["library"], _MODULES["metrics"], _plot_utils()


def _plot_utils() -> ModuleType:
    if "plot_utils" not in _MODULES:
        import matplotlib

        matplotlib.use("Agg", force=False)
        from rliable import plot_utils

        _MODULES["plot_utils"] = plot_utils
    return _MODULES["plot_utils"]


def version() -> str:
    """The installed rliable's version."""
    from importlib.metadata import version as dist_version

    return dist_version("rliable")


@contextlib.contextmanager
def seeded(seed: int) -> Iterator[None]:
    """NumPy's global legacy generator seeded ``seed`` inside the block, restored after.

    (rliable's ``random_state`` arguments are left unset: arch deprecates them, and the
    stratified resampling does not read them.)
    """
    saved = np.random.get_state()  # noqa: NPY002  (rliable draws from the global stream)
    np.random.seed(seed)  # noqa: NPY002
    try:
        yield
    finally:
        np.random.set_state(saved)  # noqa: NPY002
