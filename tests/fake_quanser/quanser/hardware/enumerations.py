"""The enumerations of Quanser's HIL API that the heli_lib backend uses (same names and values)."""


class Clock:
    """Clocks that time HIL tasks."""
    __slots__ = ()
    SYSTEM_CLOCK_4 = -4
    SYSTEM_CLOCK_3 = -3
    SYSTEM_CLOCK_2 = -2
    SYSTEM_CLOCK_1 = -1
    HARDWARE_CLOCK_0 = 0
    HARDWARE_CLOCK_1 = 1
    HARDWARE_CLOCK_2 = 2
    HARDWARE_CLOCK_3 = 3


class EncoderQuadratureMode:
    """Quadrature decoding of the encoder inputs."""
    __slots__ = ()
    NONE = 0
    X1 = 1
    X2 = 2
    X4 = 4


class DigitalState:
    """Digital output states on watchdog expiration."""
    LOW = 0
    HIGH = 1
    TRISTATE = 2
    NO_CHANGE = 3


class IntegerProperty:
    """Integer properties of a board (the channel counts the fake reports)."""
    __slots__ = ()
    NUMBER_OF_ANALOG_INPUTS = 16
    NUMBER_OF_ENCODER_INPUTS = 17
    NUMBER_OF_DIGITAL_INPUTS = 18
    NUMBER_OF_OTHER_INPUTS = 19
    NUMBER_OF_ANALOG_OUTPUTS = 20
    NUMBER_OF_PWM_OUTPUTS = 21
    NUMBER_OF_DIGITAL_OUTPUTS = 22
