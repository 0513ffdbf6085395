"""HILError as in the Quanser SDK: an error code and ``get_error_message()``."""

# A few of Quanser's QERR codes (negative return values of the C API), by name.
QERR_INVALID_CARD_TYPE = -48
QERR_INVALID_CARD_HANDLE = -1
QERR_INVALID_TASK_HANDLE = -2
QERR_BUFFER_TOO_SMALL = -13
QERR_CHANNEL_OUT_OF_RANGE = -60
QERR_WATCHDOG_EXPIRED = -285
QERR_TASK_NOT_STARTED = -98

_MESSAGES = {
    QERR_INVALID_CARD_TYPE: "The card type is not recognized.",
    QERR_INVALID_CARD_HANDLE: "An invalid card handle was passed (the card is not open).",
    QERR_INVALID_TASK_HANDLE: "An invalid task handle was passed.",
    QERR_BUFFER_TOO_SMALL: "The buffer is too small for the number of channels.",
    QERR_CHANNEL_OUT_OF_RANGE: "A channel number is out of range for this card.",
    QERR_WATCHDOG_EXPIRED: "The watchdog timer has expired; outputs are in their expiration "
                           "state until watchdog_clear.",
    QERR_TASK_NOT_STARTED: "The task has not been started.",
}


class HILError(Exception):
    """A HIL call failed; ``error_code`` is the negative QERR code."""

    def __init__(self, error_code: int):
        super().__init__(error_code)
        self.error_code = int(error_code)

    def get_error_message(self) -> str:
        """Text for the error code."""
        return _MESSAGES.get(self.error_code, f"HIL error {self.error_code}")

    def __str__(self) -> str:
        return f"HILError {self.error_code}: {self.get_error_message()}"
