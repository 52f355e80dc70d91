"""A fake Quanser HIL card with the simulated link behind it, for running the driver without
the rig.

It has the methods of ``quanser.hardware.HIL`` the driver uses, with the same names,
arguments and buffers (see :mod:`hil`), and the same blocking, clock-paced ``task_read``:
sample k of a started task is returned at t0 + k·h on ``time.monotonic`` (a read that is
late returns at once, as a card's task buffer would; one that falls more than
``samples_in_buffer`` samples behind raises an overflow error, as the card does).

Behind the card is the rig, wired as the driver's parameters say (:mod:`wiring`):

    DAQ output v (clipped to ±daq_range) → amplifier → V = s_a·G·v (0 if the enable line is off)
    τ = SRV02 motor model of V at the true hub rate (:func:`motor.torque`)
    the flexlink_sim Plant holds τ over each period h and steps (exact ZOH)
    encoder: the whole count of ξ (:meth:`wiring.Encoder.counts`), relative to the last
             set_encoder_counts
    strain gauge: the rig sensor's voltage of the root curvature (flexlink_sim RigSensors:
             first-mode calibration, l·α m/V, noise, ADC clip and quantization), times the
             gauge sign, plus a constant offset (which the driver must measure and remove)

Before ``task_start`` the link does not move (it is at rest, or wherever the initial state
puts it); it advances one period per sample read.

For tests: every call that changes the card (open, write_analog, write_digital,
set_encoder_counts, task_start/stop/delete, close) is appended as one JSON line to
``log_path``, so a test in another process can check, e.g., that the last voltage written
was 0 V and was followed by close. Fault hooks (task time in s; < 0: never):
``fail_read_after`` makes the first task_read at or after that time raise FakeHILError;
``hang_read_after`` makes it block until the task is stopped or the card closed (a hung
read); ``fail_write_after`` makes every write_analog from then on raise (nothing written);
``glitch_at`` adds ``glitch_counts`` to the encoder for that one sample; ``fail_open``
makes open raise.

The watchdog is the HIL API's (``watchdog_set_analog_expiration_state(channels,
num_channels, voltages)``, ``watchdog_start(timeout)``, ``watchdog_reload()`` → False if it
had expired, ``watchdog_is_expired()``, ``watchdog_stop()``, ``watchdog_clear()``): once
started, if it is not reloaded within the timeout, a thread of the card's own sets the
analog outputs to their expiration states (logged as "watchdog_expired" with the volts) and
every write_analog fails until watchdog_clear. With ``watchdog: false`` the card has none
(the calls raise, as on a board without one).
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TextIO

from flexlink_common.validation import FromMapping, boolean, integer, non_negative, real
from flexlink_sim.params import LinkParams
from flexlink_sim.plant import Plant, PlantConfig
from flexlink_sim.sensors import RigSensorConfig, RigSensors

from . import motor
from .hil import HilApi
from .motor import MotorParams
from .wiring import Wiring

HARDWARE_CLOCK_0 = 0
INFINITE = 0x7FFFFFFF  # HIL.INFINITE
N_CHANNELS = 8  # channels 0..7 of each kind exist on the fake card

# error codes (negative, as the HIL API's); the messages say what happened
ERR_NOT_OPEN = -1001
ERR_INVALID_CHANNEL = -1002
ERR_BUFFER_OVERFLOW = -1003
ERR_INJECTED_READ = -1004
ERR_INJECTED_OPEN = -1005
ERR_BAD_ARGUMENT = -1006
ERR_INJECTED_WRITE = -1007
ERR_WATCHDOG_EXPIRED = -1008
ERR_NOT_SUPPORTED = -1009


class FakeHILError(Exception):
    """Like quanser.hardware.HILError: an ``error_code`` and ``get_error_message()``."""

    def __init__(self, error_code: int, message: str) -> None:
        super().__init__(message)
        self.error_code = error_code
        self._message = message

    def get_error_message(self, locale: Any = None, buffer_size: int = -1) -> str:
        return self._message


@dataclass(frozen=True)
class FakeCardConfig(FromMapping):
    """The simulated rig behind the fake card (``fake.*`` parameters of the driver)."""

    WHERE = "fake"

    initial_state: str = "rest"  # flexlink_sim initial state: rest | paper
    xi0: float = 0.0  # initial hub angle (rad)
    n_elements: int = 19
    integrator: str = "zoh"
    link: Mapping[str, float] = field(default_factory=dict)  # LinkParams overrides
    gauge_offset: float = 0.05  # V the gauge reads with the link straight
    noise_std: float = 0.005  # V of gauge noise
    adc_bits: int = 12  # Q2-USB (Q8-USB: 16)
    adc_range: float = 10.0  # ± V of the analog input
    seed: int = 0
    log_path: str = ""  # JSON-lines log of every call that changes the card ("" none)
    fail_read_after: float = -1.0  # s of task time; < 0: never
    fail_open: bool = False
    hang_read_after: float = -1.0  # s of task time, then task_read blocks; < 0: never
    fail_write_after: float = -1.0  # s of task time, then write_analog fails; < 0: never
    glitch_at: float = -1.0  # s of task time of one glitched encoder sample; < 0: never
    glitch_counts: int = 400
    watchdog: bool = True  # the card has the HIL watchdog

    def __post_init__(self) -> None:
        where = "fake"
        object.__setattr__(self, "xi0", real(where, "xi0", self.xi0))
        object.__setattr__(self, "n_elements",
                           integer(where, "n_elements", self.n_elements, minimum=2))
        object.__setattr__(self, "link", dict(LinkParams.from_mapping(self.link).as_dict()))
        for name in ("gauge_offset",):
            object.__setattr__(self, name, real(where, name, getattr(self, name)))
        object.__setattr__(self, "noise_std", non_negative(where, "noise_std", self.noise_std))
        object.__setattr__(self, "adc_bits", integer(where, "adc_bits", self.adc_bits, minimum=1))
        object.__setattr__(self, "adc_range", non_negative(where, "adc_range", self.adc_range))
        if self.adc_range == 0:
            raise ValueError("fake: adc_range must be > 0, got adc_range=0")
        object.__setattr__(self, "seed", integer(where, "seed", self.seed))
        if not isinstance(self.log_path, str):
            raise ValueError(f"fake: log_path must be a string, got log_path={self.log_path!r}")
        object.__setattr__(self, "fail_read_after",
                           real(where, "fail_read_after", self.fail_read_after))
        object.__setattr__(self, "fail_open", boolean(where, "fail_open", self.fail_open))
        for name in ("hang_read_after", "fail_write_after", "glitch_at"):
            object.__setattr__(self, name, real(where, name, getattr(self, name)))
        if isinstance(self.glitch_counts, bool) or not isinstance(self.glitch_counts, int):
            raise ValueError(f"fake: glitch_counts must be an integer, got "
                             f"glitch_counts={self.glitch_counts!r}")
        object.__setattr__(self, "watchdog", boolean(where, "watchdog", self.watchdog))
        if abs(self.gauge_offset) >= self.adc_range:
            raise ValueError(f"fake: gauge_offset must be inside ±adc_range, got "
                             f"gauge_offset={self.gauge_offset!r}")
        self.plant_config(1e-3)  # validates initial_state, integrator

    def plant_config(self, period: float) -> PlantConfig:
        return PlantConfig.from_mapping({
            "link": dict(self.link), "n_elements": self.n_elements,
            "integrator": self.integrator, "period": period,
            "initial_state": self.initial_state, "xi0": self.xi0, "torque_limit": 100.0})


class _Task:
    def __init__(self, samples_in_buffer: int, analog: list[int], encoder: list[int]) -> None:
        self.samples_in_buffer = samples_in_buffer
        self.analog = analog
        self.encoder = encoder
        self.running = False
        self.deleted = False
        self.k = 0
        self.t0 = 0.0
        self.h = 0.0
        self.num_samples = 0
        self.stopped = threading.Event()


def _ints(name: str, values: Sequence[int] | None, n: int) -> list[int]:
    if n < 0:
        raise FakeHILError(ERR_BAD_ARGUMENT, f"{name}: negative channel count {n}")
    if n == 0:
        return []
    if values is None or len(values) < n:
        raise FakeHILError(ERR_BAD_ARGUMENT, f"{name}: {n} channels requested, buffer "
                           f"holds {0 if values is None else len(values)}")
    out = [int(v) for v in values[:n]]
    for c in out:
        if not 0 <= c < N_CHANNELS:
            raise FakeHILError(ERR_INVALID_CHANNEL,
                               f"{name}: channel {c} does not exist (0..{N_CHANNELS - 1})")
    return out


class FakeHIL:
    """A fake HIL card. Construct with the rig it stands for, then ``open`` as the real one."""

    def __init__(self, config: FakeCardConfig, wiring: Wiring, motor_params: MotorParams,
                 period: float, paced: bool = True) -> None:
        """``paced`` False (offline tests only): task_read returns at once, as fast as the
        caller reads, with the same samples."""
        self.config = config
        self.paced = paced
        self.wiring = wiring
        self.motor = motor_params
        self.period = period
        self._open = False
        self._log: TextIO | None = None
        self._lock = threading.Lock()
        self._analog_out = [0.0] * N_CHANNELS
        self._digital_out = [0] * N_CHANNELS
        self._encoder_offset = [0] * N_CHANNELS
        self._tasks: list[_Task] = []
        self._samples_read = 0  # by any task since open (logged with every call)
        self.plant: Plant | None = None
        self._task_time = 0.0  # s: task time of the latest sample read
        self._wd_states: dict[int, float] = {}
        self._wd_timeout = 0.0
        self._wd_reloaded = 0.0
        self._wd_expired = False
        self._wd_stop = threading.Event()
        self._wd_thread: threading.Thread | None = None

    # -- card ----------------------------------------------------------------------------
    def open(self, card_type: str, card_identifier: str = "0") -> None:
        self.close()
        if self.config.fail_open:
            raise FakeHILError(ERR_INJECTED_OPEN,
                               f"fake card {card_type} {card_identifier}: injected open error "
                               "(fake.fail_open)")
        c = self.config
        self.plant = Plant(c.plant_config(self.period))
        self._y = self.plant.outputs()  # the true outputs at the current sample
        self._sensors = RigSensors(self.period, self.plant.model.tip_per_root_curvature(),
                                   RigSensorConfig(
                                       encoder_counts=self.wiring.encoder.counts_per_rev,
                                       gauge_m_per_volt=self.wiring.gauge.m_per_volt,
                                       adc_bits=c.adc_bits, adc_range_v=c.adc_range,
                                       noise_std_v=c.noise_std, seed=c.seed))
        self._analog_out = [0.0] * N_CHANNELS
        self._digital_out = [0] * N_CHANNELS
        self._encoder_offset = [0] * N_CHANNELS
        self._samples_read = 0
        if c.log_path:
            self._log = open(c.log_path, "a", buffering=1)  # line-buffered: readable live
        self._open = True
        self._record("open", card_type=card_type, card_identifier=card_identifier)

    def close(self) -> None:
        if not self._open:
            return
        self._watchdog_halt()
        for task in self._tasks:
            task.running = False
            task.stopped.set()
        self._tasks.clear()
        self._record("close")
        self._open = False
        if self._log is not None:
            self._log.close()
            self._log = None

    def is_valid(self) -> bool:
        return self._open

    # -- immediate I/O -------------------------------------------------------------------
    def write_analog(self, channels: Sequence[int], num_channels: int,
                     buffer: Sequence[float]) -> None:
        self._check_open()
        chans = _ints("write_analog", channels, num_channels)
        values = [float(v) for v in buffer[:num_channels]]
        c = self.config
        if c.fail_write_after >= 0 and self._task_time >= c.fail_write_after:
            self._record("write_analog_error", error_code=ERR_INJECTED_WRITE, volts=values)
            raise FakeHILError(ERR_INJECTED_WRITE, f"fake card: injected write error at task "
                               f"time {self._task_time:.3f} s (fake.fail_write_after)")
        if self._wd_expired:
            self._record("write_analog_error", error_code=ERR_WATCHDOG_EXPIRED, volts=values)
            raise FakeHILError(ERR_WATCHDOG_EXPIRED, "fake card: the watchdog has expired; "
                               "outputs are in their expiration states until watchdog_clear")
        with self._lock:
            for ch, v in zip(chans, values, strict=True):
                self._analog_out[ch] = v
        self._record("write_analog", channels=chans, volts=values)

    def write_digital(self, channels: Sequence[int], num_channels: int,
                      buffer: Sequence[int]) -> None:
        self._check_open()
        chans = _ints("write_digital", channels, num_channels)
        states = [1 if v else 0 for v in buffer[:num_channels]]
        with self._lock:
            for ch, v in zip(chans, states, strict=True):
                self._digital_out[ch] = v
        self._record("write_digital", channels=chans, states=states)

    def set_digital_directions(self, input_channels: Sequence[int] | None,
                               num_input_channels: int, output_channels: Sequence[int] | None,
                               num_output_channels: int) -> None:
        self._check_open()
        _ints("set_digital_directions", input_channels, num_input_channels)
        outs = _ints("set_digital_directions", output_channels, num_output_channels)
        self._record("set_digital_directions", outputs=outs)

    def set_encoder_counts(self, channels: Sequence[int], num_channels: int,
                           counts: Sequence[int]) -> None:
        self._check_open()
        chans = _ints("set_encoder_counts", channels, num_channels)
        with self._lock:
            for ch, value in zip(chans, counts[:num_channels], strict=True):
                self._encoder_offset[ch] = int(value) - self._true_counts(ch)
        self._record("set_encoder_counts", channels=chans, counts=list(counts[:num_channels]))

    def read_analog(self, channels: Sequence[int], num_channels: int,
                    buffer: list[float]) -> None:
        self._check_open()
        chans = _ints("read_analog", channels, num_channels)
        with self._lock:
            for i, ch in enumerate(chans):
                buffer[i] = self._analog_in(ch)

    def read_encoder(self, channels: Sequence[int], num_channels: int,
                     buffer: list[int]) -> None:
        self._check_open()
        chans = _ints("read_encoder", channels, num_channels)
        with self._lock:
            for i, ch in enumerate(chans):
                buffer[i] = self._encoder(ch)

    # -- tasks ---------------------------------------------------------------------------
    def task_create_reader(self, samples_in_buffer: int,
                           analog_channels: Sequence[int] | None, num_analog_channels: int,
                           encoder_channels: Sequence[int] | None, num_encoder_channels: int,
                           digital_channels: Sequence[int] | None, num_digital_channels: int,
                           other_channels: Sequence[int] | None, num_other_channels: int
                           ) -> _Task:
        self._check_open()
        if samples_in_buffer < 1:
            raise FakeHILError(ERR_BAD_ARGUMENT, f"samples_in_buffer must be >= 1, got "
                               f"{samples_in_buffer}")
        if num_digital_channels or num_other_channels:
            raise FakeHILError(ERR_BAD_ARGUMENT, "the fake card's reader task reads analog "
                               "and encoder inputs only")
        task = _Task(int(samples_in_buffer),
                     _ints("task_create_reader", analog_channels, num_analog_channels),
                     _ints("task_create_reader", encoder_channels, num_encoder_channels))
        self._tasks.append(task)
        self._record("task_create_reader", analog=task.analog, encoder=task.encoder,
                     samples_in_buffer=task.samples_in_buffer)
        return task

    def task_start(self, task: _Task, clock: int, frequency: float, num_samples: int) -> None:
        self._check_task(task)
        if task.running:
            raise FakeHILError(ERR_BAD_ARGUMENT, "task already running")
        if not frequency > 0 or abs(1.0 / frequency - self.period) > 1e-9 * self.period:
            raise FakeHILError(ERR_BAD_ARGUMENT,
                               f"fake card: task frequency {frequency} Hz differs from the "
                               f"simulated rig's rate {1.0 / self.period} Hz")
        task.h = 1.0 / frequency
        task.num_samples = int(num_samples)
        task.k = 0
        task.stopped.clear()
        task.running = True
        task.t0 = time.monotonic()
        self._record("task_start", clock=int(clock), frequency=float(frequency),
                     num_samples=int(num_samples))

    def task_read(self, task: _Task, num_samples: int, analog_buffer: list[float] | None,
                  encoder_buffer: list[int] | None, digital_buffer: Any,
                  other_buffer: Any) -> int:
        """Block until samples k..k+num_samples−1 are due, then return them (the number
        read: fewer if the task stops or has taken all its samples)."""
        self._check_task(task)
        if num_samples > task.samples_in_buffer:
            raise FakeHILError(ERR_BAD_ARGUMENT, "num_samples exceeds samples_in_buffer")
        na, ne = len(task.analog), len(task.encoder)
        read = 0
        for i in range(num_samples):
            if not task.running or task.k >= task.num_samples:
                break
            due = task.t0 + task.k * task.h
            delay = due - time.monotonic() if self.paced else 0.0
            if delay > 0:
                if task.stopped.wait(delay):
                    break
            elif -delay > task.samples_in_buffer * task.h:
                raise FakeHILError(ERR_BUFFER_OVERFLOW,
                                   f"task buffer overflow: the reader is {-delay:.3f} s behind "
                                   f"({task.samples_in_buffer} samples in buffer)")
            c = self.config
            if c.hang_read_after >= 0 and task.k * task.h >= c.hang_read_after:
                self._record("task_read_hang", at=task.k * task.h)
                task.stopped.wait()  # until task_stop, task_delete or close
                break
            if c.fail_read_after >= 0 and task.k * task.h >= c.fail_read_after:
                self._record("task_read_error", error_code=ERR_INJECTED_READ)
                raise FakeHILError(ERR_INJECTED_READ,
                                   f"fake card: injected read error at task time "
                                   f"{task.k * task.h:.3f} s (fake.fail_read_after)")
            with self._lock:
                if task.k > 0:
                    self._step()
                for j, ch in enumerate(task.analog):
                    if analog_buffer is not None:
                        analog_buffer[i * na + j] = self._analog_in(ch)
                glitch = (c.glitch_counts if c.glitch_at >= 0
                          and task.k == round(c.glitch_at / task.h) else 0)
                for j, ch in enumerate(task.encoder):
                    if encoder_buffer is not None:
                        encoder_buffer[i * ne + j] = self._encoder(ch) + glitch
                self._task_time = task.k * task.h
            task.k += 1
            self._samples_read += 1
            read += 1
        return read

    def task_stop(self, task: _Task) -> None:
        self._check_task(task)
        task.running = False
        task.stopped.set()
        self._record("task_stop", samples=task.k)

    def task_delete(self, task: _Task) -> None:
        self._check_task(task)
        task.running = False
        task.stopped.set()
        task.deleted = True
        self._tasks.remove(task)
        self._record("task_delete")

    # -- watchdog ------------------------------------------------------------------------
    def watchdog_set_analog_expiration_state(self, channels: Sequence[int], num_channels: int,
                                             buffer: Sequence[float]) -> None:
        self._check_watchdog()
        chans = _ints("watchdog_set_analog_expiration_state", channels, num_channels)
        with self._lock:
            for ch, v in zip(chans, buffer[:num_channels], strict=True):
                self._wd_states[ch] = float(v)
        self._record("watchdog_set_analog_expiration_state", channels=chans,
                     volts=[float(v) for v in buffer[:num_channels]])

    def watchdog_start(self, timeout: float) -> None:
        self._check_watchdog()
        if not timeout > 0:
            raise FakeHILError(ERR_BAD_ARGUMENT, f"watchdog timeout must be > 0, got {timeout}")
        self._watchdog_halt()
        self._wd_timeout = float(timeout)
        self._wd_reloaded = time.monotonic()
        self._wd_stop.clear()
        self._wd_thread = threading.Thread(target=self._watchdog_run, name="fake-hil-watchdog",
                                           daemon=True)
        self._wd_thread.start()
        self._record("watchdog_start", timeout=self._wd_timeout)

    def watchdog_reload(self) -> bool:
        self._check_watchdog()
        with self._lock:
            if self._wd_expired:
                return False
            self._wd_reloaded = time.monotonic()
        return True

    def watchdog_is_expired(self) -> bool:
        self._check_watchdog()
        return self._wd_expired

    def watchdog_stop(self) -> None:
        self._check_watchdog()
        self._watchdog_halt()
        self._record("watchdog_stop")

    def watchdog_clear(self) -> None:
        self._check_watchdog()
        self._wd_expired = False
        self._record("watchdog_clear")

    def _check_watchdog(self) -> None:
        self._check_open()
        if not self.config.watchdog:
            raise FakeHILError(ERR_NOT_SUPPORTED, "fake card: this board has no watchdog "
                               "(fake.watchdog: false)")

    def _watchdog_halt(self) -> None:
        self._wd_stop.set()
        thread, self._wd_thread = self._wd_thread, None
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=1.0)

    def _watchdog_run(self) -> None:
        while not self._wd_stop.wait(self._wd_timeout / 10):
            with self._lock:
                if time.monotonic() - self._wd_reloaded <= self._wd_timeout:
                    continue
                self._wd_expired = True
                for ch, v in self._wd_states.items():
                    self._analog_out[ch] = v
                states = dict(self._wd_states)
            self._record("watchdog_expired", channels=list(states), volts=list(states.values()))
            return

    # -- the rig -------------------------------------------------------------------------
    def motor_volts(self) -> float:
        """Armature voltage the amplifier is applying now."""
        w = self.wiring
        if w.channels.amplifier_enable >= 0 and not self._digital_out[w.channels.amplifier_enable]:
            return 0.0
        r = w.amplifier.daq_range
        v = min(max(self._analog_out[w.channels.motor_output], -r), r)
        return w.amplifier.motor_volts(v)

    def _step(self) -> None:
        tau = motor.torque(self.motor, self.motor_volts(), self._y.xi_dot)
        self.plant.advance(tau)
        self._y = self.plant.outputs()

    def _true_counts(self, ch: int) -> int:
        if ch != self.wiring.channels.encoder_input:
            return 0
        return self.wiring.encoder.counts(self._y.xi)

    def _encoder(self, ch: int) -> int:
        return self._true_counts(ch) + self._encoder_offset[ch]

    def _analog_in(self, ch: int) -> float:
        if ch != self.wiring.channels.gauge_input:
            return 0.0
        g = self.wiring.gauge
        v = self._sensors.gauge_volts(self._y.curvature_root)
        return g.sign * v + self.config.gauge_offset

    # -- bookkeeping ---------------------------------------------------------------------
    def _check_open(self) -> None:
        if not self._open:
            raise FakeHILError(ERR_NOT_OPEN, "fake card is not open")

    def _check_task(self, task: _Task) -> None:
        self._check_open()
        if not isinstance(task, _Task) or task.deleted or task not in self._tasks:
            raise FakeHILError(ERR_BAD_ARGUMENT, "invalid task handle")

    def _record(self, call: str, **data: Any) -> None:
        if self._log is None:
            return
        line = {"t": time.monotonic(), "k": self._samples_read, "call": call, **data}
        self._log.write(json.dumps(line) + "\n")


def fake_api(config: FakeCardConfig, wiring: Wiring, motor_params: MotorParams,
             period: float) -> HilApi:
    """An HilApi whose HIL() is a fake card standing for this rig."""

    def make() -> FakeHIL:
        return FakeHIL(config, wiring, motor_params, period)

    return HilApi(make, FakeHILError, HARDWARE_CLOCK_0, INFINITE)


def read_log(path: str) -> list[dict[str, Any]]:
    """The fake card's call log (a partial last line, from a live writer, is skipped)."""
    out = []
    with open(path) as f:
        for line in f:
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                continue
    return out


def motor_output(log: Sequence[Mapping[str, Any]], channel: int = 0) -> float | None:
    """What the card's analog output ``channel`` holds at the end of the log: the last value
    a write_analog or the watchdog's expiry set on it (None: never set)."""
    value = None
    for e in log:
        if e["call"] in ("write_analog", "watchdog_expired") and channel in e["channels"]:
            value = e["volts"][e["channels"].index(channel)]
    return value


def last_writes(log: Sequence[Mapping[str, Any]]) -> list[float]:
    """Motor-channel voltages in the order written (first channel of each write)."""
    return [e["volts"][0] for e in log if e["call"] == "write_analog"]


