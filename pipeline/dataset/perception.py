"""The perception set: pre-action frames of many scenes, labelled with the scene, for the
policies' training-only perception losses.

A demonstration teaches the strike and, through its first frame, where the rack is; 815
training demonstrations are 815 rack poses, too few for a 3 mm localiser (the encoder places
training racks to 2 mm and held-out racks to 7 mm, experiments E-019 and E-023 in docs/experiments.md). A perception
sample is the frame a demonstration starts from (arms at the operator's home pose, right after
`ChimeWorld.reset`, the scene drawn by `sample_scene` from the same randomisation) with that
scene's record, without the strike. Rendering one takes ~17 ms with a `SharedRenderer`, so
tens of thousands of scenes cost minutes where demonstrations would cost hours. A dataset frame
has been through two lossy codecs (JPEG in the MCAP recording, the dataset's video codec), which
move a rendered pixel by 3 levels on average and 45+ at edges; `through_dataset_codecs` puts the
perception frames through the same two, so both sets show the encoder the same kind of image.

Scene i is drawn from `SeedSequence([PERCEPTION_STREAM, seed, i])`, a stream that no
collection (`[seed, episode]`) or evaluation suite draws from. Written as
`frames.safetensors` (`frames`: (N, H, W, 3) uint8), `scenes.json` (the N scene records) and
`card.json`, into a temp directory renamed into place when complete.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from tqdm import tqdm

from infra.atomic import atomic_write_json
from infra.outputs import atomic_output, claim_output
from pipeline.dataset.config import PerceptionConfig
from pipeline.record.mcap_io import JPEG_QUALITY, decode_jpeg, encode_jpeg
from pipeline.sim.config import WorldConfig
from pipeline.sim.render import SharedRenderer
from pipeline.sim.scene import Scene, sample_scene
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.operator import home_pose

PERCEPTION_STREAM = 0x70657263  # "perc": the first entropy word of every perception scene's seed
FRAMES_FILE, SCENES_FILE, CARD_FILE = "frames.safetensors", "scenes.json", "card.json"
# the video options LeRobotDataset.create's streaming encoder uses (lerobot 0.4.4): GOP 2, CRF 30,
# SVT-AV1 preset 12, yuv420p
VIDEO_OPTIONS = {"libsvtav1": {"g": "2", "crf": "30", "preset": "12"}, "h264": {"g": "2", "crf": "30"}, "hevc": {"g": "2", "crf": "30"}}


def perception_scene(world: WorldConfig, seed: int, index: int) -> Scene:
    """Scene `index` of the perception set with `seed` (a function of (seed, index) only)."""
    rng = np.random.default_rng(np.random.SeedSequence([PERCEPTION_STREAM, seed, index]))
    return sample_scene(world.rack, world.randomization, world.sound.detune_cents_max, rng, world.layouts)


def render_perception_frames(world: WorldConfig, teleop: TeleopConfig, scenes: list[Scene], progress: bool = False) -> np.ndarray:
    """Pre-action frames (N, H, W, 3) uint8 of `scenes`: arms at home, seen by the ego camera."""
    frames = np.empty((len(scenes), world.camera.height, world.camera.width, 3), dtype=np.uint8)
    if not scenes:
        return frames
    q_home = home_pose(teleop)
    template = ChimeWorld(world, scenes[0])
    with SharedRenderer(template.model, world.camera.height, world.camera.width) as renderer:
        for i, scene in enumerate(tqdm(scenes, desc="perception", unit="scene", disable=not progress)):
            w = ChimeWorld(world, scene, renderer=renderer)
            w.reset(q_home)
            frames[i] = w.render()
    return frames


def through_dataset_codecs(frames: np.ndarray, vcodec: str, fps: int) -> np.ndarray:
    """`frames` (N, H, W, 3) uint8 after a demonstration frame's path into the dataset: JPEG as
    recorded (`pipeline.record.mcap_io`), then one `vcodec` video stream at `fps` with the dataset
    encoder's options, decoded back to RGB."""
    import io
    import os

    import av

    os.environ.setdefault("SVT_LOG", "1")  # SVT-AV1 logs every encoder setting unless told errors only
    if vcodec not in VIDEO_OPTIONS:
        raise ValueError(f"build.vcodec: the perception set knows the options of {sorted(VIDEO_OPTIONS)}, got {vcodec!r}")
    if len(frames) == 0:
        return frames
    buffer = io.BytesIO()
    with av.open(buffer, "w", format="mp4") as container:
        stream = container.add_stream(vcodec, rate=fps, options=VIDEO_OPTIONS[vcodec])
        stream.pix_fmt, stream.height, stream.width = "yuv420p", frames.shape[1], frames.shape[2]
        for frame in frames:
            container.mux(stream.encode(av.VideoFrame.from_ndarray(decode_jpeg(encode_jpeg(frame)), format="rgb24")))
        container.mux(stream.encode())
    buffer.seek(0)
    with av.open(buffer) as container:
        decoded = np.stack([f.to_ndarray(format="rgb24") for f in container.decode(video=0)])
    if decoded.shape != frames.shape:
        raise RuntimeError(f"video round trip returned {decoded.shape[0]} frames of {decoded.shape[1:]}, expected {frames.shape}")
    return decoded


def write_perception_set(
    out: Path | str,
    world: WorldConfig,
    teleop: TeleopConfig,
    config: PerceptionConfig,
    vcodec: str,
    progress: bool = True,
    force: bool = False,
) -> dict:
    """Render the set, pass it through the dataset's codecs (`vcodec`: params build.vcodec) and
    write it to `out` (replaced atomically); returns the card."""
    from safetensors.numpy import save_file

    claim_output(out, "perception", force=force)  # before minutes of rendering
    scenes = [perception_scene(world, config.seed, i) for i in range(config.scenes)]
    frames = through_dataset_codecs(render_perception_frames(world, teleop, scenes, progress), vcodec, int(round(world.physics.control_hz)))
    with atomic_output(out, "perception", force=force) as tmp:
        save_file({"frames": frames}, str(tmp / FRAMES_FILE))
        atomic_write_json(tmp / SCENES_FILE, [s.to_dict() for s in scenes])
        card = {
            "scenes": config.scenes,
            "seed": config.seed,
            "stream": PERCEPTION_STREAM,
            "frame_shape": list(frames.shape[1:]),
            "content": "pre-action ego frame (arms at the home pose) of each scene, labelled with its record",
            "codecs": f"JPEG q{JPEG_QUALITY} then {vcodec} {VIDEO_OPTIONS[vcodec]}",
        }  # no timings: the training stages read this folder, and its bytes follow params and seed alone (E-057)
        atomic_write_json(tmp / CARD_FILE, card)
    return card


def read_perception_set(root: Path | str) -> tuple[np.ndarray, list[dict]]:
    """(frames (N, H, W, 3) uint8, N scene records) of a written set; errors name the file."""
    from safetensors.numpy import load_file

    root = Path(root)
    for name in (FRAMES_FILE, SCENES_FILE):
        if not (root / name).exists():
            raise FileNotFoundError(f"{root}: no {name}; write the perception set with `copolicy perception`")
    frames = load_file(str(root / FRAMES_FILE)).get("frames")
    if frames is None or frames.dtype != np.uint8 or frames.ndim != 4 or frames.shape[-1] != 3:
        raise ValueError(f"{root / FRAMES_FILE}: expected a 'frames' tensor (N, H, W, 3) uint8")
    try:
        scenes = json.loads((root / SCENES_FILE).read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{root / SCENES_FILE}: not valid JSON ({exc})") from None
    if not isinstance(scenes, list) or len(scenes) != len(frames):
        raise ValueError(f"{root / SCENES_FILE}: expected a list of {len(frames)} scene records (one per frame)")
    return frames, scenes
