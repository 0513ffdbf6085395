"""The part of Quanser's ``ErrorCode`` enumeration that the HIL fake raises.

Names and numbers as in the SDK's ``quanser.common`` (``ErrorCode``); the C API returns
them negated, and ``HIL`` raises ``HILError(result)`` with that negative number. The
descriptions are short summaries of the SDK's docstrings.
"""


class ErrorCode:
    """Symbolic names of Quanser error codes (positive numbers)."""
    __slots__ = ()

    INVALID_CARD_HANDLE = 88
    """The t_card handle is not a valid card (e.g. the card is closed)."""
    INVALID_TASK_HANDLE = 105
    """An invalid task handle was passed (e.g. the task was deleted)."""
    BUFFER_OVERFLOW = 111
    """For a read, the task buffer has overflowed: the caller did not keep up with the
    sampling rate."""
    INVALID_ENCODER_INPUT_CHANNEL = 124
    """An encoder input channel number is not valid on this board."""
    INVALID_DIGITAL_INPUT_CHANNEL = 127
    """A digital input channel number is not valid on this board."""
    INVALID_ANALOG_OUTPUT_CHANNEL = 133
    """An analog output channel number is not valid on this board."""
    INVALID_DIGITAL_OUTPUT_CHANNEL = 139
    """A digital output channel number is not valid on this board."""
    CONFLICTING_DIGITAL_DIRECTIONS = 143
    """A digital channel was given as both an input and an output."""
    CLOCK_NOT_SUPPORTED = 144
    """The clock is not supported by the driver of this board."""
    CLOCK_FREQUENCY_NOT_POSITIVE = 149
    """The clock frequency is zero or negative."""
    TOO_MANY_SAMPLES_FOR_BUFFER = 159
    """A read asked for more samples than the task buffers."""
    MISSING_ENCODER_INPUT_BUFFER = 161
    """Not enough buffer space for the encoder channels of the read."""
    MISSING_ANALOG_OUTPUT_BUFFER = 164
    """Not enough values for the analog output channels of the write."""
    UNRECOGNIZED_BOARD_TYPE = 179
    """The board type is not recognized."""
    HIL_SET_ANALOG_OUTPUT_RANGES_NOT_SUPPORTED = 461
    """hil_set_analog_output_ranges is not supported by this particular card."""
    HIL_WATCHDOG_STOP = 596
    """hil_watchdog_stop is not supported by this particular card."""
    HIL_WATCHDOG_IS_EXPIRED = 598
    """hil_watchdog_is_expired is not supported by this particular card."""
    HIL_WATCHDOG_CLEAR = 599
    """hil_watchdog_clear is not supported by this particular card."""
    HIL_INVALID_DIGITAL_STATE = 600
    """A digital state is not one of low, high, tristate, no change."""
    ANALOG_EXPIRATION_STATE_NOT_ZERO = 601
    """This board only supports resetting the analog outputs to zero on expiry."""
    DIGITAL_EXPIRATION_STATE_NOT_TRISTATE = 602
    """This board only supports resetting the digital outputs to tristate on expiry."""
    ANALOG_EXPIRATIONS_NOT_CONFIGURED = 604
    """Some analog expiration states are missing: if any is configured, all must be."""
    DIGITAL_EXPIRATIONS_NOT_CONFIGURED = 605
    """Some digital expiration states are missing: if any is configured, all must be."""
    Q8_SERIES_EXPIRATIONS_NOT_CONFIGURED = 614
    """The Q8 series needs every analog and digital output configured for expiry, not
    just some of the channels."""
    HIL_GET_INTEGER_PROPERTY_NOT_SUPPORTED = 675
    """hil_get_integer_property is not supported by this particular card."""
    PROPERTY_NOT_RECOGNIZED = 681
    """A property was not recognized by the board-specific driver."""
