"""Is each sensor delivering fresh, changing readings? Real sensors are noisy: a reading that
repeats exactly is stuck; a sensor that sends nothing new for a while has dropped out.

The thresholds come with each sensor's description (mavlink_io.sensors.SENSORS): today the IMU
is stuck after 25 identical samples (0.1 s at 250 Hz) and out after 0.1 s; the magnetometer
and the barometer after 10 and 0.5 s; the GPS is out after 2 s without a 3D fix.
Times are simulated seconds. `update` returns the transitions to report ("imu stuck",
"imu back", ...). The flight controller uses only healthy sensors (see process.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from mavlink_io.sensors import SENSORS

FROZEN_SAMPLES = {s.name: s.stuck_samples for s in SENSORS}
STALE_S = {s.name: s.stale_s for s in SENSORS}


@dataclass
class _Track:
    last_value: tuple | None = None
    repeats: int = 0
    last_fresh_s: float | None = None
    healthy: bool = True


@dataclass
class SensorHealth:
    tracks: dict = field(default_factory=lambda: {name: _Track() for name in STALE_S})
    faults_seen: int = 0

    def observe(self, sensor: str, t_s: float, value: tuple) -> None:
        """A new reading of `sensor` (only for readings marked as updated)."""
        track = self.tracks[sensor]
        if value == track.last_value:
            track.repeats += 1
            return
        track.last_value, track.repeats, track.last_fresh_s = value, 0, t_s

    def healthy(self, sensor: str) -> bool:
        return self.tracks[sensor].healthy

    def update(self, t_s: float) -> list[str]:
        events = []
        for name, track in self.tracks.items():
            if track.last_fresh_s is None:
                continue  # not started yet
            stuck = track.repeats >= FROZEN_SAMPLES[name]
            out = t_s - track.last_fresh_s > STALE_S[name]
            healthy = not (stuck or out)
            if healthy != track.healthy:
                track.healthy = healthy
                if not healthy:
                    self.faults_seen += 1
                events.append(f"{name} back" if healthy else
                              f"{name} {'stuck' if stuck else 'out'}")
        return events
