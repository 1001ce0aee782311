"""JSON schemas of the MCAP channels. All message timestamps are {sec, nsec} of session time;
MCAP log times are the same instant in nanoseconds."""

from __future__ import annotations

TIME = {
    "type": "object",
    "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0}},
    "required": ["sec", "nsec"],
}

# Field layout of Foxglove's foxglove.CompressedImage JSON schema (bytes are base64).
COMPRESSED_IMAGE = {
    "title": "foxglove.CompressedImage",
    "type": "object",
    "properties": {
        "timestamp": TIME,
        "frame_id": {"type": "string"},
        "data": {"type": "string", "contentEncoding": "base64"},
        "format": {"type": "string"},
    },
    "required": ["timestamp", "frame_id", "data", "format"],
}

JOINT_STATE = {
    "title": "copolicy.JointState",
    "description": "Measured joint positions (rad) and velocities (rad/s) of both arms.",
    "type": "object",
    "properties": {
        "timestamp": TIME,
        "name": {"type": "array", "items": {"type": "string"}},
        "position": {"type": "array", "items": {"type": "number"}},
        "velocity": {"type": "array", "items": {"type": "number"}},
    },
    "required": ["timestamp", "name", "position", "velocity"],
}

JOINT_COMMAND = {
    "title": "copolicy.JointCommand",
    "description": "Commanded joint-position targets (rad) at the control rate; tau is their sequence.",
    "type": "object",
    "properties": {
        "timestamp": TIME,
        "name": {"type": "array", "items": {"type": "string"}},
        "position": {"type": "array", "items": {"type": "number"}},
    },
    "required": ["timestamp", "name", "position"],
}

CONTACT_EVENT = {
    "title": "copolicy.ContactEvent",
    "description": "A debounced contact: strike, mute, frame, occluder or tube_tube. Impulse in N·s.",
    "type": "object",
    "properties": {
        "timestamp": TIME,
        "kind": {"enum": ["strike", "mute", "frame", "occluder", "tube_tube"]},
        "arm": {"type": "string"},
        "tube": {"type": "integer"},
        "other": {"type": "integer"},
        "t_start_s": {"type": "number"},
        "t_end_s": {"type": "number"},
        "impulse_ns": {"type": "number"},
        "point_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
        "contact_fraction": {"type": "number"},
        "approach_speed_mps": {"type": "number"},
        "muted": {"type": "boolean"},
    },
    "required": ["timestamp", "kind", "arm", "tube", "t_start_s", "impulse_ns"],
}

AUDIO_CHUNK = {
    "title": "copolicy.AudioChunk",
    "description": "Mono 16-bit little-endian PCM; `timestamp` is the first sample's time.",
    "type": "object",
    "properties": {
        "timestamp": TIME,
        "sample_rate": {"type": "integer"},
        "channels": {"const": 1},
        "encoding": {"const": "pcm_s16le"},
        "data": {"type": "string", "contentEncoding": "base64"},
    },
    "required": ["timestamp", "sample_rate", "channels", "encoding", "data"],
}

EPISODE_META = {
    "title": "copolicy.EpisodeMeta",
    "description": "The demonstration's scene, note plan N^r, constraints c and configuration.",
    "type": "object",
    "properties": {"timestamp": TIME, "episode_index": {"type": "integer"}, "seed": {"type": "integer"}},
    "required": ["timestamp", "episode_index", "seed", "scene", "plan", "constraints", "strike"],
}

EPISODE_OUTCOME = {
    "title": "copolicy.EpisodeOutcome",
    "description": "The expert strike's assessment (Acc_a criteria).",
    "type": "object",
    "properties": {"timestamp": TIME, "success": {"type": "boolean"}, "reason": {"type": "string"}},
    "required": ["timestamp", "success", "reason"],
}

# topic -> schema
CHANNELS = {
    "/camera/ego": COMPRESSED_IMAGE,
    "/joint_states": JOINT_STATE,
    "/joint_commands": JOINT_COMMAND,
    "/events/contact": CONTACT_EVENT,
    "/audio": AUDIO_CHUNK,
    "/episode/meta": EPISODE_META,
    "/episode/outcome": EPISODE_OUTCOME,
}
