"""procc: a declarative scene language for procedural modelling, and its compiler.

Public API (see procc.api): ``load``, ``check``, ``build``, ``emit``, ``write``, ``render``.
"""

__version__ = "0.1.0"


from procc.api import Options, build, check, emit, evaluator, load, render, write  # noqa: E402
from procc.errors import (BackendError, CheckError, EvalError, LimitExceeded,  # noqa: E402
                          ProcError, ProcErrors, ProcImportError, ProcSyntaxError, RenderError,
                          SourceSpan)

__all__ = ["__version__", "load", "check", "build", "emit", "write", "render", "evaluator",
           "Options", "ProcError", "ProcErrors", "ProcSyntaxError", "ProcImportError",
           "CheckError", "EvalError", "LimitExceeded", "BackendError", "RenderError",
           "SourceSpan"]
