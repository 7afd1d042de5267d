"""A griffe extension for the API reference: no builtin's docstring shown as ours.

mkdocstrings inspects tethersat at import (``force_inspection``: SystemParams' fields and
docstring come from the schema), and griffe's inspector gives an attribute without a
docstring of its own the docstring of its value's type: ``Run.lam`` (a float) read "Convert a
string or number to a floating point number, if possible", ``Run.rhs_evaluations`` int's.
This drops a docstring that is a builtin type's (tests/test_browser.py searches the built
site for them). Upstream (griffe): an inspected attribute should not inherit its value's
type's ``__doc__``.
"""

from __future__ import annotations

import builtins
import inspect
from typing import Any

import griffe
import numpy as np

# the docstrings of every builtin type and of numpy's scalar and array types
BUILTIN_DOCS = {
    inspect.cleandoc(t.__doc__)
    for t in [
        *(v for v in vars(builtins).values() if isinstance(v, type)),
        np.ndarray,
        np.float64,
        np.int64,
        np.bool_,
    ]  # fmt: skip
    if t.__doc__
}


class NoBuiltinDocstrings(griffe.Extension):
    """Drop an attribute's docstring when it is a builtin type's, not written for it."""

    def on_attribute_instance(self, *, attr: griffe.Attribute, **kwargs: Any) -> None:
        if attr.docstring is not None and inspect.cleandoc(attr.docstring.value) in BUILTIN_DOCS:
            attr.docstring = None
