"""Write one demonstration to an MCAP file and read it back with full validation.

Every reader in the project goes through `read_episode`, which raises `CorruptRecordingError`
naming the file and what is wrong (bad magic, truncation, CRC mismatch, missing channel, count or
timestamp inconsistencies) instead of returning partial data.
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from infra.atomic import atomic_open
from infra.config_loading import config_to_dict
from pipeline.record.schemas import CHANNELS
from pipeline.sim.constraints import constraint_names
from pipeline.sim.contacts import ContactEvent
from pipeline.sim.scene import scene_rack
from pipeline.sim.world import JOINT_NAMES
from pipeline.teleop.demo import Demonstration

FORMAT_VERSION = "copolicy-episode/2"  # 2: strike.tip_touch_m, handle_pitch, vector
AUDIO_CHUNK_S = 0.1
JPEG_QUALITY = 92


class CorruptRecordingError(ValueError):
    """An MCAP episode file is unreadable or inconsistent."""

    def __init__(self, path: Path | str, problem: str):
        super().__init__(f"{path}: {problem}")
        self.path = Path(path)
        self.problem = problem


def _stamp(t_s: float) -> dict[str, int]:
    ns = int(round(t_s * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _ns(t_s: float) -> int:
    return int(round(t_s * 1e9))


def encode_jpeg(frame_rgb: np.ndarray) -> bytes:
    """An (H, W, 3) uint8 RGB frame as JPEG bytes at the recording quality."""
    ok, buf = cv2.imencode(".jpg", cv2.cvtColor(frame_rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()


def decode_jpeg(data: bytes) -> np.ndarray:
    """JPEG bytes -> (H, W, 3) uint8 RGB."""
    image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise ValueError("not a decodable JPEG")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)


def episode_meta(demo: Demonstration, world_config: Any, teleop_config: Any, horizon: int, control_hz: float) -> dict:
    """The `/episode/meta` message. `notes` and `rack_spacing_m` are the rack the episode was
    played on (its scene's layout where it has one); `world_config` is the configuration as given."""
    s = demo.strike
    rack = scene_rack(world_config.rack, demo.scene)
    return {
        "format": FORMAT_VERSION,
        "episode_index": demo.episode_index,
        "seed": demo.seed,
        "scene": demo.scene.to_dict(),
        "plan": demo.plan.to_dict(),
        "target_tube": demo.target_tube,
        "target_note": demo.plan.notes[0].pitch,
        "constraints": [float(v) for v in demo.constraints],
        "constraint_names": constraint_names(),
        "strike": {
            "mode": s.mode,
            "arm": s.arm,
            "height_fraction": s.height_fraction,
            "speed_mps": s.target.speed_mps,
            "strike_ticks": s.solved.strike_ticks,
            "standoff_m": s.solved.standoff_m,
            "travel_dir": [float(v) for v in s.target.travel_dir],
            "tip_touch_m": [float(v) for v in s.target.tip_touch_m],
            "handle_pitch": float(s.target.handle_pitch),
            "vector": [float(v) for v in s.target.to_vector()],  # the task-space strike, STRIKE_VECTOR_NAMES
        },
        "reachable": demo.reachable,
        "scene_draws": demo.scene_draws,
        "tube_frequencies_hz": [float(v) for v in demo.tube_frequencies_hz],
        "tube_lengths_m": [float(v) for v in demo.tube_lengths_m],
        "notes": list(rack.notes),
        "rack_spacing_m": float(rack.spacing_m),
        "joint_names": list(JOINT_NAMES),
        "control_hz": control_hz,
        "horizon_steps": horizon,
        "audio_rate_hz": world_config.physics.audio_rate_hz,
        "world_config": config_to_dict(world_config),
        "teleop_config": config_to_dict(teleop_config),
    }


def write_episode(path: Path | str, demo: Demonstration, world_config: Any, teleop_config: Any) -> None:
    """Write `demo` to `path` atomically (zstd-chunked MCAP, JSON-schema channels)."""
    horizon = len(demo.times_s)
    control_hz = world_config.physics.control_hz
    with atomic_open(path, "wb") as handle:
        writer = Writer(handle, compression=CompressionType.ZSTD)
        writer.start(profile="", library="copolicy")
        channel = {}
        for topic, schema in CHANNELS.items():
            sid = writer.register_schema(name=schema["title"], encoding="jsonschema", data=json.dumps(schema).encode())
            channel[topic] = writer.register_channel(topic=topic, message_encoding="json", schema_id=sid)
        seq = dict.fromkeys(CHANNELS, 0)

        def put(topic: str, t_s: float, message: dict) -> None:
            message = {"timestamp": _stamp(t_s), **message}
            writer.add_message(channel[topic], _ns(t_s), json.dumps(message, sort_keys=True).encode(), _ns(t_s), seq[topic])
            seq[topic] += 1

        put("/episode/meta", 0.0, episode_meta(demo, world_config, teleop_config, horizon, control_hz))
        names = list(JOINT_NAMES)
        for k, t in enumerate(demo.times_s):
            put("/camera/ego", t, {"frame_id": "ego", "format": "jpeg", "data": base64.b64encode(encode_jpeg(demo.frames[k])).decode()})
            put(
                "/joint_states",
                t,
                {"name": names, "position": demo.joint_positions[k].tolist(), "velocity": demo.joint_velocities[k].tolist()},
            )
            put("/joint_commands", t, {"name": names, "position": demo.commands[k].tolist()})
        for event in demo.events:
            put("/events/contact", event.t_start_s, event.to_dict())
        rate = world_config.physics.audio_rate_hz
        pcm = (np.clip(demo.audio, -1.0, 1.0) * 32767.0).round().astype("<i2")
        step = int(AUDIO_CHUNK_S * rate)
        for start in range(0, len(pcm), step):
            put(
                "/audio",
                start / rate,
                {
                    "sample_rate": rate,
                    "channels": 1,
                    "encoding": "pcm_s16le",
                    "data": base64.b64encode(pcm[start : start + step].tobytes()).decode(),
                },
            )
        end_s = float(demo.times_s[-1]) + 1.0 / control_hz
        put("/episode/outcome", end_s, {**demo.outcome.to_dict(), "n_events": len(demo.events)})
        writer.add_metadata("copolicy", {"format": FORMAT_VERSION, "episode_index": str(demo.episode_index), "seed": str(demo.seed)})
        writer.finish()


@dataclass
class EpisodeRecord:
    """A demonstration as read back from MCAP."""

    path: Path
    meta: dict
    outcome: dict
    times_s: np.ndarray  # (H,)
    jpeg_frames: list[bytes]  # H JPEG images
    joint_positions: np.ndarray  # (H, 12) rad
    joint_velocities: np.ndarray  # (H, 12) rad/s
    commands: np.ndarray  # (H, 12) rad = tau
    events: list[ContactEvent]
    audio: np.ndarray  # (n,) float32
    audio_rate_hz: int

    def frame(self, k: int) -> np.ndarray:
        """Decoded frame k: (H, W, 3) uint8 RGB."""
        return decode_jpeg(self.jpeg_frames[k])

    @property
    def rack_spacing_m(self) -> float:
        """Tube spacing (m) of the rack the episode was played on (recordings made before layouts
        existed name only the configured rack's)."""
        return float(self.meta.get("rack_spacing_m", self.meta["world_config"]["rack"]["spacing_m"]))

    def summary(self) -> dict:
        """The episode flattened to one JSON-ready row, the one schema of the collect manifest's
        entries and the dataset's side table (`meta/copolicy_episodes.parquet`): where it came
        from, what it played (onset in s, tempo in BPM), how the expert did, the scene as recorded."""
        meta, outcome = self.meta, self.outcome
        note = meta["plan"]["notes"][0]
        return {
            "source_file": self.path.name,
            "collection_seed": meta["seed"],
            "source_index": meta["episode_index"],
            "target_note": meta["target_note"],
            "target_tube": meta["target_tube"],
            "arm": meta["strike"]["arm"],
            "mode": meta["strike"]["mode"],
            "velocity": note["velocity"],
            "tempo_bpm": meta["plan"]["tempo_bpm"],
            "onset_s": meta["plan"]["lead_in_s"],
            "expert_success": outcome["success"],
            "expert_reason": outcome["reason"],
            "impulse_ns": outcome["impulse_ns"],
            "n_frames": len(self.jpeg_frames),
            "notes": list(meta["notes"]),
            "rack_spacing_m": self.rack_spacing_m,
            "occluded": [int(i) for i in meta["scene"]["occluded"]],
            "vibrating": [int(v["tube"]) for v in meta["scene"]["vibrating"]],
            "scene": meta["scene"],
        }


def _load_messages(path: Path) -> dict[str, list[tuple[int, dict]]]:
    by_topic: dict[str, list[tuple[int, dict]]] = {topic: [] for topic in CHANNELS}
    try:
        with open(path, "rb") as handle:
            reader = make_reader(handle, validate_crcs=True)
            header = reader.get_header()
            if header.library != "copolicy":
                raise CorruptRecordingError(path, f"not a copolicy recording (library {header.library!r})")
            summary = reader.get_summary()
            if summary is None:
                raise CorruptRecordingError(path, "no summary section: the file is truncated or was not finished")
            for _, channel, message in reader.iter_messages(log_time_order=False):
                if channel.topic in by_topic:
                    by_topic[channel.topic].append((message.log_time, json.loads(message.data)))
    except CorruptRecordingError:
        raise
    except FileNotFoundError:
        raise CorruptRecordingError(path, "file not found") from None
    except Exception as exc:  # mcap, zstd, struct and JSON errors all mean the same thing here
        raise CorruptRecordingError(path, f"unreadable MCAP ({type(exc).__name__}: {exc})") from exc
    return by_topic


def read_episode(path: Path | str) -> EpisodeRecord:
    """Read and validate one episode file."""
    path = Path(path)
    topics = _load_messages(path)
    for topic in ("/episode/meta", "/episode/outcome", "/camera/ego", "/joint_states", "/joint_commands", "/audio"):
        if not topics[topic]:
            raise CorruptRecordingError(path, f"channel {topic} has no messages")
    meta = topics["/episode/meta"][0][1]
    if meta.get("format") != FORMAT_VERSION:
        raise CorruptRecordingError(path, f"/episode/meta.format is {meta.get('format')!r}, expected {FORMAT_VERSION!r}")
    horizon = int(meta["horizon_steps"])
    for topic in ("/camera/ego", "/joint_states", "/joint_commands"):
        stamps = [t for t, _ in topics[topic]]
        if len(stamps) != horizon:
            raise CorruptRecordingError(path, f"{topic} has {len(stamps)} messages, expected horizon_steps={horizon}")
        if any(b <= a for a, b in zip(stamps, stamps[1:])):
            raise CorruptRecordingError(path, f"{topic} timestamps are not strictly increasing")
    try:
        frames = [base64.b64decode(m["data"], validate=True) for _, m in topics["/camera/ego"]]
        positions = np.array([m["position"] for _, m in topics["/joint_states"]], dtype=np.float64)
        velocities = np.array([m["velocity"] for _, m in topics["/joint_states"]], dtype=np.float64)
        commands = np.array([m["position"] for _, m in topics["/joint_commands"]], dtype=np.float64)
        pcm = b"".join(base64.b64decode(m["data"], validate=True) for _, m in topics["/audio"])
        events = [ContactEvent.from_dict({k: v for k, v in m.items() if k != "timestamp"}) for _, m in topics["/events/contact"]]
    except (KeyError, ValueError, TypeError) as exc:
        raise CorruptRecordingError(path, f"malformed message field ({type(exc).__name__}: {exc})") from exc
    n_joints = len(meta["joint_names"])
    for name, array in (
        ("/joint_states.position", positions),
        ("/joint_states.velocity", velocities),
        ("/joint_commands.position", commands),
    ):
        if array.shape != (horizon, n_joints):
            raise CorruptRecordingError(path, f"{name} has shape {array.shape}, expected ({horizon}, {n_joints})")
        if not np.isfinite(array).all():
            raise CorruptRecordingError(path, f"{name} contains NaN or inf")
    times = np.array([t for t, _ in topics["/camera/ego"]], dtype=np.float64) / 1e9
    audio = np.frombuffer(pcm, dtype="<i2").astype(np.float32) / 32767.0
    outcome = topics["/episode/outcome"][0][1]
    return EpisodeRecord(path, meta, outcome, times, frames, positions, velocities, commands, events, audio, int(meta["audio_rate_hz"]))
