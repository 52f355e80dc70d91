"""The Quanser HIL API (``quanser.hardware``), imported lazily, and the driver's card session.

The calls are those of Quanser's Python HIL API and its examples (hil_task_read_continuously,
position_control): ``HIL()`` + ``open(card_type, card_identifier)``, ``write_analog(channels,
num_channels, buffer)``, ``write_digital``, ``set_digital_directions``,
``set_encoder_counts(channels, num_channels, counts)``, ``read_analog``,
``task_create_reader(samples_in_buffer, analog_channels, num_analog_channels,
encoder_channels, num_encoder_channels, digital_channels, num_digital_channels,
other_channels, num_other_channels)``, ``task_start(task, clock, frequency, num_samples)``,
``task_read(task, num_samples, analog_buffer, encoder_buffer, digital_buffer,
other_buffer)`` (blocks until the hardware clock has taken the samples; returns how many),
``task_stop``, ``task_delete``, ``close``; the card's watchdog:
``watchdog_set_analog_expiration_state(channels, num_channels, buffer)`` (the safe output
values), ``watchdog_start(timeout)``, ``watchdog_reload()`` (False if it had already
expired: the card then holds the expiration states and refuses writes until
``watchdog_clear()``), ``watchdog_stop()``; failures raise ``HILError`` (``error_code``,
``get_error_message()``). Channels are uint32 arrays ('I'), voltages doubles ('d'),
counts int32 ('i'), digital states t_boolean ('b').

:class:`CardSession` is the order the driver uses them in, with 0 V written on every way out,
and it keeps what it knows of the output (:meth:`CardSession.output_report`): the last
voltage the card accepted, and whether the card's watchdog is armed, so a log never says
"0 V written" when the write failed.
"""

from __future__ import annotations

import array
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from flexlink_common.validation import ConfigError

from .wiring import Wiring

INSTALL_HELP = """\
the Quanser HIL Python API (module quanser.hardware) is not installed. It comes with the
Quanser SDK, not from PyPI:
  * Windows (Q2-USB, Q8-USB, QPIDe are supported there): run install_quanser_sdk.exe from
    https://github.com/quanser/quanser_sdk_win64 (or use an existing QUARC installation),
    then install the Python API into this environment:
      python -m pip install --upgrade --find-links "%QSDK_DIR%python"
          "%QSDK_DIR%python\\quanser_api-<version>-py2.py3-none-any.whl"
    (one command; with QUARC: "%QUARC_DIR%\\python" instead of "%QSDK_DIR%python").
  * Linux: follow https://github.com/quanser/quanser_sdk_linux (configure_repo.sh, then
    sudo apt-get install quanser-sdk python3-quanser-apis); if you run from a virtual
    environment, pip-install the quanser_api wheel the SDK ships into it, or create the venv
    with --system-site-packages. Check that README's list of supported devices for your DAQ.
  Then check: python -c "from quanser.hardware import HIL; print(HIL.get_version())"
Without the rig, set card_type: fake (the simulated link behind a fake card)."""


class WatchdogExpired(RuntimeError):
    """The card's watchdog expired before a reload: it has set the outputs to 0 V."""


class HardwareUnavailable(ConfigError):
    """The Quanser SDK is missing, or the card cannot be opened: the driver cannot start."""


@dataclass(frozen=True)
class HilApi:
    """The part of quanser.hardware the driver uses (or the fake card's stand-ins)."""

    HIL: Callable[[], Any]  # constructs an unopened card object
    HILError: type[Exception]
    hardware_clock_0: int  # Clock.HARDWARE_CLOCK_0
    infinite: int  # HIL.INFINITE: a task that runs until stopped


def load_quanser() -> HilApi:
    """Import quanser.hardware now; a missing SDK raises HardwareUnavailable with the fix."""
    try:
        from quanser.hardware import HIL, Clock, HILError  # lazy on purpose: the SDK is optional
    except ImportError as e:
        raise HardwareUnavailable(f"{INSTALL_HELP}\n(import error: {e})") from e
    return HilApi(HIL, HILError, int(Clock.HARDWARE_CLOCK_0), int(HIL.INFINITE))


def error_text(e: BaseException) -> str:
    """An HILError's message (Quanser's text if it provides one)."""
    get = getattr(e, "get_error_message", None)
    if callable(get):
        try:
            return f"{get()} (error {getattr(e, 'error_code', '?')})"
        except Exception:  # the message lookup itself failed; keep the code
            pass
    return f"{type(e).__name__}: {e}"


def _channels(*numbers: int) -> array.array:
    return array.array("I", numbers)


class CardSession:
    """One open card: zero the encoder, measure the gauge offset, run the reader task,
    write the motor voltage; :meth:`close` always ends with 0 V written and the card closed.

    Not thread-safe by itself: while the task runs, the driver's read thread is the only
    caller, except :meth:`close` as a last resort when that thread does not end.
    """

    def __init__(self, api: HilApi, card_type: str, card_id: str, wiring: Wiring) -> None:
        self.api = api
        self.card_type, self.card_id = card_type, card_id
        self.wiring = wiring
        ch = wiring.channels
        self._ao = _channels(ch.motor_output)
        self._ai = _channels(ch.gauge_input)
        self._enc = _channels(ch.encoder_input)
        self._do = _channels(ch.amplifier_enable) if ch.amplifier_enable >= 0 else None
        self._volts_out = array.array("d", [0.0])
        self._volts_in = array.array("d", [0.0])
        self._counts = array.array("i", [0])
        self.card: Any = None
        self.task: Any = None
        self.running = False
        self.written: float | None = None  # the last voltage the card accepted
        self.write_error = ""  # why the last write failed ("" if it did not)
        self.watchdog = False  # the card's watchdog is armed
        self.watchdog_timeout = 0.0
        self.watchdog_expired = False

    # -- configure ---------------------------------------------------------------------
    def open(self) -> None:
        """Open the card, write 0 V, amplifier disabled, encoder zeroed."""
        card = self.api.HIL()
        card.open(self.card_type, self.card_id)
        self.card = card
        self.write(0.0)
        if self._do is not None:
            card.set_digital_directions(None, 0, self._do, 1)
            self.amplifier(False)
        card.set_encoder_counts(self._enc, 1, array.array("i", [0]))

    def measure_offset(self, samples: int) -> tuple[float, float]:
        """Mean and standard deviation (V) of ``samples`` immediate gauge readings."""
        values = []
        for _ in range(samples):
            self.card.read_analog(self._ai, 1, self._volts_in)
            values.append(self._volts_in[0])
        mean = math.fsum(values) / len(values)
        var = math.fsum((v - mean) ** 2 for v in values) / len(values)
        return mean, math.sqrt(var)

    def create_task(self, samples_in_buffer: int) -> None:
        """A reader task on the gauge's analog input and the hub encoder."""
        self.task = self.card.task_create_reader(
            samples_in_buffer, self._ai, 1, self._enc, 1, None, 0, None, 0)

    # -- activate / deactivate ---------------------------------------------------------
    def amplifier(self, on: bool) -> None:
        if self._do is not None and self.card is not None:
            self.card.write_digital(self._do, 1, array.array("b", [1 if on else 0]))

    def start(self, frequency: float) -> None:
        self.card.task_start(self.task, self.api.hardware_clock_0, frequency,
                             self.api.infinite)
        self.running = True

    def read(self) -> tuple[int, float] | None:
        """Block for the next hardware-clocked sample: (encoder counts, gauge volts), or
        None once the task has stopped."""
        n = self.card.task_read(self.task, 1, self._volts_in, self._counts, None, None)
        if n < 1:
            return None
        return self._counts[0], self._volts_in[0]

    def write(self, daq_volts: float) -> None:
        """Write the motor channel, then reload the card's watchdog (if armed); a failed write
        raises (and is remembered), an expired watchdog raises WatchdogExpired."""
        self._volts_out[0] = daq_volts
        try:
            self.card.write_analog(self._ao, 1, self._volts_out)
        except Exception as e:
            self.write_error = error_text(e)
            raise
        self.written, self.write_error = daq_volts, ""
        if self.watchdog and not self.card.watchdog_reload():
            self.watchdog_expired = True
            raise WatchdogExpired("the card's watchdog expired before this write: the card "
                                  "set its outputs to 0 V")

    def arm_watchdog(self, timeout: float) -> str:
        """The card's own watchdog: 0 V on the motor channel if no write reloads it within
        ``timeout`` s. Returns '' when armed, else why not (a board without one)."""
        try:
            self.card.watchdog_set_analog_expiration_state(self._ao, 1, array.array("d", [0.0]))
            self.card.watchdog_start(timeout)
            self.watchdog_timeout = float(timeout)
        except Exception as e:  # AttributeError (an API without it) or HILError (a board)
            self.watchdog = False
            return error_text(e)
        self.watchdog, self.watchdog_expired = True, False
        return ""

    def disarm_watchdog(self) -> list[str]:
        """Stop the card's watchdog and clear an expiry (so 0 V can be written again)."""
        if not self.watchdog or self.card is None:
            return []
        self.watchdog = False
        errors = self._attempt("watchdog_stop", self.card.watchdog_stop)
        if self.watchdog_expired:
            errors += self._attempt("watchdog_clear", self.card.watchdog_clear)
        return errors

    @property
    def zero_written(self) -> bool:
        """The card took 0 V at the last write."""
        return self.written == 0.0 and not self.write_error

    def _await_watchdog(self) -> None:
        end = time.monotonic() + 2 * self.watchdog_timeout
        while time.monotonic() < end:
            try:
                if self.card.watchdog_is_expired():
                    self.watchdog_expired = True
                    return
            except Exception:  # the card is failing: nothing more to learn from it
                return
            time.sleep(self.watchdog_timeout / 10)

    def output_report(self) -> str:
        """What is known of the motor output now, for the log: honest when writes failed."""
        if self.zero_written:
            return "0 V written" + (" (after the card's watchdog had expired and set 0 V)"
                                    if self.watchdog_expired else "")
        last = "no voltage" if self.written is None else f"{self.written:+.3f} V"
        dog = (" (the card's watchdog expired: it set 0 V itself)" if self.watchdog_expired
               else " (the card's watchdog, armed, sets 0 V on expiry)" if self.watchdog
               else "; THE MOTOR MAY STILL BE DRIVEN: switch the amplifier off")
        return (f"0 V NOT written ({self.write_error or 'no write since'}); the last voltage "
                f"the card accepted was {last}{dog}")

    def stop(self) -> list[str]:
        """Stop and delete the task and the card's watchdog; returns the errors met (each step
        is attempted)."""
        errors: list[str] = self.disarm_watchdog()
        if self.task is not None and self.card is not None:
            if self.running:
                errors += self._attempt("task_stop", self.card.task_stop, self.task)
            errors += self._attempt("task_delete", self.card.task_delete, self.task)
        self.running = False
        self.task = None
        return errors

    def safe_idle(self) -> list[str]:
        """0 V and amplifier off (the card stays open); an expired watchdog is cleared first
        (its outputs are already at 0 V) so that the 0 V write is taken."""
        if self.card is None:
            return []
        errors = []
        if self.watchdog_expired:
            errors += self.disarm_watchdog()
        errors += self._attempt("write_analog(0 V)", self.write, 0.0)
        errors += self._attempt("amplifier off", self.amplifier, False)
        return errors

    def close(self) -> list[str]:
        """0 V, amplifier off, task stopped and deleted, 0 V again, card closed; every step
        attempted whatever failed before. When 0 V could not be written and the card's
        watchdog is armed, it is left to expire first (it sets 0 V itself), within twice its
        timeout. Returns the errors met."""
        if self.card is None:
            return []
        errors = self.safe_idle()
        if not self.zero_written and self.watchdog:
            self._await_watchdog()
        errors += self.stop()
        errors += self._attempt("write_analog(0 V)", self.write, 0.0)
        errors += self._attempt("close", self.card.close)
        self.card = None
        return errors

    @property
    def is_open(self) -> bool:
        return self.card is not None

    def _attempt(self, what: str, fn: Callable[..., Any], *args: Any) -> list[str]:
        try:
            fn(*args)
        except Exception as e:  # keep going: the next step may still be safe
            return [f"{what}: {error_text(e)}"]
        return []
