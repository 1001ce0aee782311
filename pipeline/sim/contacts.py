"""Contact-based event detection: strikes, muting contacts, frame/occluder/neighbour touches.

Each physics step the monitor reads `data.contact`, sums the normal force over time into an
impulse (N·s) per touching pair, and merges touches of one pair separated by less than the
debounce window into one event. A mallet–tube event is a *strike* when the mallet approaches
the tube faster than `strike_speed_min_mps` at first touch, otherwise a *mute* (a swinging tube
running into a resting mallet); a strike that stays on the tube longer than `max_dwell_s`
(15 ms: a push, not a strike that rebounds) also mutes it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import mujoco
import numpy as np

from pipeline.sim.config import ContactConfig

EVENT_KINDS = ("strike", "mute", "frame", "occluder", "tube_tube")


@dataclass
class ContactEvent:
    """One debounced contact. `tube` is the tube index (or the first tube for tube_tube);
    `other` is the second tube for tube_tube, else -1. Positions in world metres."""

    kind: str
    arm: str  # "left", "right" or "" when no mallet is involved
    tube: int
    other: int
    t_start_s: float
    t_end_s: float
    impulse_ns: float
    point_m: tuple[float, float, float]
    contact_fraction: float  # contact height along the tube, 0 = top end, 1 = bottom; -1 if no tube
    approach_speed_mps: float  # mallet speed towards the tube at first touch
    muted: bool  # the tube's ringing is damped by this contact

    def to_dict(self) -> dict:
        """The event as JSON values."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> ContactEvent:
        """The event `to_dict` wrote."""
        values = dict(data)
        values["point_m"] = tuple(values["point_m"])
        return cls(**values)


@dataclass
class _Open:
    event: ContactEvent
    last_seen_s: float
    force_sum: float = 0.0
    weighted_point: np.ndarray = field(default_factory=lambda: np.zeros(3))


class ContactMonitor:
    """Accumulates debounced contact events for one episode."""

    def __init__(self, model: mujoco.MjModel, config: ContactConfig, tube_lengths_m: np.ndarray):
        self.model = model
        self.config = config
        self.tube_lengths_m = np.asarray(tube_lengths_m)
        self._role: dict[int, tuple[str, str, int]] = {}  # geom id -> (role, arm, index)
        for gid in range(model.ngeom):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, gid) or ""
            if name.endswith("_mallet"):
                self._role[gid] = ("mallet", name.split("_")[0], -1)
            elif name.startswith("tube") and name[4:].isdigit():
                self._role[gid] = ("tube", "", int(name[4:]))
            elif name.startswith("occluder"):
                self._role[gid] = ("occluder", "", int(name[8:]))
            elif name in ("crossbar", "post_left", "post_right"):
                self._role[gid] = ("frame", "", -1)
        self._open: dict[tuple, _Open] = {}
        self.events: list[ContactEvent] = []
        self._force = np.zeros(6)
        self._vel = np.zeros(6)

    def _point_velocity(self, data: mujoco.MjData, geom_id: int, point: np.ndarray) -> np.ndarray:
        mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_GEOM, geom_id, self._vel, 0)
        return self._vel[3:] + np.cross(self._vel[:3], point - data.geom_xpos[geom_id])

    def _contact_fraction(self, data: mujoco.MjData, tube_geom: int, tube: int, point: np.ndarray) -> float:
        axis = data.geom_xmat[tube_geom].reshape(3, 3)[:, 2]
        along = float(np.dot(point - data.geom_xpos[tube_geom], axis))  # + towards the top
        return float(np.clip(0.5 - along / self.tube_lengths_m[tube], 0.0, 1.0))

    def step(self, data: mujoco.MjData) -> None:
        """Read this physics step's contacts (call after `mj_step`)."""
        t = float(data.time)
        dt = float(self.model.opt.timestep)
        for i in range(data.ncon):
            contact = data.contact[i]
            r1 = self._role.get(contact.geom1)
            r2 = self._role.get(contact.geom2)
            if r1 is None or r2 is None:
                continue
            (g1, g2) = (contact.geom1, contact.geom2)
            if r2[0] == "mallet" or (r1[0] == "tube" and r2[0] == "tube" and r1[2] > r2[2]):
                r1, r2, g1, g2 = r2, r1, g2, g1  # mallet first; lower tube index first
            mujoco.mj_contactForce(self.model, data, i, self._force)
            normal_force = abs(float(self._force[0]))
            point = np.array(contact.pos)
            key = (r1[0], r1[1], r1[2], r2[0], r2[2])
            current = self._open.get(key)
            if current is None:
                current = self._start_event(data, r1, r2, g1, g2, point, t)
                self._open[key] = current
            current.last_seen_s = t
            current.event.t_end_s = t
            current.event.impulse_ns += normal_force * dt
            current.force_sum += normal_force
            current.weighted_point += normal_force * point
        self._close_stale(t)

    def _start_event(self, data, r1, r2, g1, g2, point, t) -> _Open:
        role1, arm, _ = r1
        role2, _, index2 = r2
        if role1 == "mallet" and role2 == "tube":
            normal = point - data.geom_xpos[g1]
            normal /= max(np.linalg.norm(normal), 1e-9)  # mallet centre -> tube
            approach = float(np.dot(self._point_velocity(data, g1, point), normal))
            tube_towards = float(-np.dot(self._point_velocity(data, g2, point), normal))
            kind = "strike" if approach >= self.config.strike_speed_min_mps and approach >= tube_towards else "mute"
            fraction = self._contact_fraction(data, g2, index2, point)
            event = ContactEvent(kind, arm, index2, -1, t, t, 0.0, tuple(point), fraction, approach, kind == "mute")
        elif role1 == "mallet":
            event = ContactEvent(role2, arm, index2 if role2 == "occluder" else -1, -1, t, t, 0.0, tuple(point), -1.0, 0.0, False)
        else:  # tube-tube
            fraction = self._contact_fraction(data, g1, r1[2], point)
            event = ContactEvent("tube_tube", "", r1[2], index2, t, t, 0.0, tuple(point), fraction, 0.0, False)
        return _Open(event, t)

    def _close_stale(self, t: float) -> None:
        for key in [k for k, o in self._open.items() if t - o.last_seen_s > self.config.debounce_s]:
            self._finish(self._open.pop(key))

    def _finish(self, item: _Open) -> None:
        event = item.event
        if item.force_sum > 0:
            event.point_m = tuple(float(v) for v in item.weighted_point / item.force_sum)
        if event.kind == "strike" and event.t_end_s - event.t_start_s > self.config.max_dwell_s:
            event.muted = True
        self.events.append(event)

    def finish(self) -> list[ContactEvent]:
        """Close all open events and return every event of the episode, ordered by start time."""
        for item in self._open.values():
            self._finish(item)
        self._open.clear()
        self.events.sort(key=lambda e: (e.t_start_s, e.kind, e.tube))
        return self.events
