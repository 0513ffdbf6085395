"""``HILError`` as in the Quanser SDK: a ``GenericError`` raised by every failing HIL call."""
from quanser.common import GenericError


class HILError(GenericError):
    """A HIL call failed; ``error_code`` is the negative Quanser error code."""

    def __str__(self) -> str:
        return f"HILError {self.error_code}: {self.get_error_message()}"
