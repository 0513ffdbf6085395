"""Fake ``quanser.common``: the error enumeration and the base exception of Quanser's SDK."""
from .enumerations import ErrorCode
from .exceptions import GenericError, get_error_message

__all__ = ["ErrorCode", "GenericError", "get_error_message"]
