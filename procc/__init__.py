"""procc: a declarative scene language for procedural modelling, and its compiler.

Public API (see procc.api): ``load``, ``check``, ``build``, ``emit``, ``write``, ``render``.
"""

__version__ = "0.1.0"


# The API is imported on first use (PEP 562), so `procc eval` and `procc --help` start fast.
_API = ("Options", "build", "check", "emit", "evaluator", "load", "render", "write")
_ERRORS = ("BackendError", "CheckError", "EvalError", "LimitExceeded", "ProcError", "ProcErrors",
           "ProcImportError", "ProcSyntaxError", "RenderError", "SourceSpan")


def __getattr__(name: str) -> object:
    if name in _API:
        from procc import api
        return getattr(api, name)
    if name in _ERRORS:
        from procc import errors
        return getattr(errors, name)
    raise AttributeError(f"module 'procc' has no attribute {name!r}")


__all__ = ["__version__", "load", "check", "build", "emit", "write", "render", "evaluator",
           "Options", "ProcError", "ProcErrors", "ProcSyntaxError", "ProcImportError",
           "CheckError", "EvalError", "LimitExceeded", "BackendError", "RenderError",
           "SourceSpan"]
