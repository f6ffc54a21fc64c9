"""The corpus's cases, one module per kind of input; importing this package registers
every module in it (a new module needs no line here)."""

import importlib
import pkgutil

for _module in pkgutil.iter_modules(__path__):
    importlib.import_module(f"{__name__}.{_module.name}")
