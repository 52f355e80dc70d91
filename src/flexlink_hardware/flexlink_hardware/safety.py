"""What keeps the rig safe: limits, a command watchdog, and a latched trip.

* torque limit: a commanded torque beyond ±torque_limit is clipped, a non-finite one zeroed
  (:func:`flexlink_sim.plant.sanitize_torque`, the simulated plant's own rule), each counted;
* voltage limit: the motor voltage of that torque (motor model, back-EMF from the measured
  rate) is clipped at ±voltage_limit;
* watchdog: no fresh torque_applied for ``watchdog_timeout`` → 0 V until commands return
  (flexlink_common.torque_hold.TorqueHold, the simulated plant's rule, in :mod:`core`);
* plausibility (flexlink_common.plausibility, the plant's and the controller's rule): an
  implausible sample (an encoder glitch) is refused: not published, 0 V for its period, the
  rate filters untouched; ``implausible_trip`` in a row trip;
* the read: a HIL read that does not return within ``read_timeout`` is ended by a supervisor
  thread (0 V written from it, the card closed); the card's own watchdog (``card_watchdog``,
  armed at activate, reloaded at every write) sets 0 V if the host stops writing at all;
* trip: |c_l| beyond ``deflection_limit``, |ξ| beyond ``angle_limit``, a non-finite
  measurement or too many implausible ones → 0 V, latched until :meth:`TripLatch.reset`
  (service ``reset_trip``), which is refused unless every measurement of the last
  ``reset_hold`` seconds was inside the limits (a link still swinging through zero is not
  "clear").
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from flexlink_common.trips import TRIP_REASONS, TripLatch, limit_violation
from flexlink_common.validation import FromMapping, integer, positive

__all__ = ["TRIP_REASONS", "SafetyConfig", "TripLatch", "limit_violation"]



@dataclass(frozen=True)
class SafetyConfig(FromMapping):

    WHERE = "safety"
    voltage_limit: float = 10.0  # V at the motor armature
    torque_limit: float = 1.2  # N·m commanded (the SRV02 stalls at ≈1.28 N·m at 10 V)
    watchdog_timeout: float = 0.1  # s without a fresh torque_applied → 0 V
    deflection_limit: float = 0.06  # m of tip deflection |c_l| → trip
    angle_limit: float = 1.6  # rad of hub angle |ξ| (from the zero at configure) → trip
    reset_hold: float = 0.5  # s inside the limits before reset_trip is accepted
    implausible_trip: int = 5  # consecutive implausible samples (each refused, 0 V) -> trip
    read_timeout: float = 0.1  # s a HIL read may block before the supervisor writes 0 V
    card_watchdog: float = 0.5  # s: the card's own watchdog (0 V on expiry), reloaded per
    #                             write (as long as the task buffer: 500 samples at 1 kHz)

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name != "implausible_trip":
                object.__setattr__(self, f.name,
                                   positive("safety", f.name, getattr(self, f.name)))
        object.__setattr__(self, "implausible_trip",
                           integer("safety", "implausible_trip", self.implausible_trip,
                                   minimum=1))

    def as_dict(self) -> dict[str, float]:
        return asdict(self)
