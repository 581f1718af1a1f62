"""Numba's on-disk cache, one folder per fibrenet source tree.

Numba keeps a cached kernel while the source file that defines it is
unchanged; it does not see changes in the files of the kernels it calls
(numba's documentation, "Notes on Caching": cache invalidation fails to
recognise changes in symbols defined in another file).  A kernel that calls
a helper of another module would keep the helper it was compiled with after
an update of that module alone, and compute with code other than the code
the provenance records.  So fibrenet's kernels are cached in a folder named
after `fibrenet.provenance.source_hash` (every source file of the
package): a change of any file compiles every kernel again, and two source
trees never share compiled code.

The folder is ``fibrenet-<source hash>`` inside ``NUMBA_CACHE_DIR`` if that
is set, else inside the package's ``__pycache__``.  Old folders are never
removed automatically (a run of the older code may still be using its
own); delete them when no such run is left.  Kernels of other packages are
cached as numba would cache them.
"""

from __future__ import annotations

import logging
import os

from numba.core import caching, config

from .provenance import source_hash

log = logging.getLogger(__name__)

#: the package folder: kernels defined in files below it are keyed
PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))

#: the unwritable folder is reported once per process
_warned: list = []

# the public names of recent numba releases, the underscored ones of older ones
_UserProvided = getattr(caching, "UserProvidedCacheLocator", None) or getattr(
    caching, "_UserProvidedCacheLocator")
_CacheImplementation = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")


def cache_folder() -> str:
    """The folder that holds this source tree's compiled kernels."""
    base = config.CACHE_DIR or os.path.join(PACKAGE_DIR, "__pycache__")
    return os.path.join(os.path.abspath(base), f"fibrenet-{source_hash()}")


class _SourceTreeLocator(_UserProvided):
    """numba's cache locator for kernels defined in fibrenet's files: the
    user-provided locator's layout below `cache_folder`."""

    def __init__(self, py_func, py_file):
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = os.path.join(cache_folder(), self.get_suitable_cache_subpath(py_file))

    @classmethod
    def from_function(cls, py_func, py_file):
        path = os.path.abspath(py_file)
        if os.path.commonpath([path, PACKAGE_DIR]) != PACKAGE_DIR:
            return None
        # the source-file mixin's constructor (the user-provided locator's
        # own requires NUMBA_CACHE_DIR); None if the folder is not writable
        locator = super(_UserProvided, cls).from_function(py_func, py_file)
        if locator is None and not _warned:
            _warned.append(True)
            log.warning("numba cache folder %s is not writable: fibrenet's kernels are "
                        "cached by numba's own rules, which miss changes in other files "
                        "(set NUMBA_CACHE_DIR to a writable folder)", cache_folder())
        return locator


def install() -> None:
    """Put `_SourceTreeLocator` first in numba's locators (idempotent).  It
    must run before the first fibrenet kernel is defined: numba picks a
    kernel's locator when the kernel is decorated."""
    classes = _CacheImplementation._locator_classes
    if _SourceTreeLocator not in classes:
        classes.insert(0, _SourceTreeLocator)
