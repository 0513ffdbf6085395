"""``GenericError`` of Quanser's SDK: an error code and ``get_error_message()``."""
from .enumerations import ErrorCode


def _descriptions() -> dict[int, str]:
    import ast
    import inspect

    from . import enumerations

    # The class docstrings after each constant are the messages (as in the SDK's source).
    tree = ast.parse(inspect.getsource(enumerations.ErrorCode))
    body = tree.body[0].body
    out = {}
    for stmt, nxt in zip(body, body[1:]):
        if (isinstance(stmt, ast.Assign) and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant) and isinstance(nxt.value.value, str)):
            out[getattr(ErrorCode, stmt.targets[0].id)] = " ".join(nxt.value.value.split())
    return out


_TEXT = _descriptions()


def get_error_message(locale, error_code, buffer_size=-1) -> str:
    """The message of a (negative or positive) Quanser error code."""
    code = abs(int(error_code))
    return _TEXT.get(code, f"Quanser error {code}")


class GenericError(Exception):
    """A Quanser error; ``error_code`` is the negative number the C API returned."""

    def __init__(self, error_code):
        super().__init__(error_code)
        self.error_code = error_code

    def get_error_message(self, locale=None, buffer_size=-1) -> str:
        return get_error_message(locale, self.error_code, buffer_size)
