"""The shared renderer and the perception set: frames equal to the demonstrations' own."""

import json

import mujoco
import numpy as np
import pytest

from pipeline.dataset.perception import (
    CARD_FILE,
    FRAMES_FILE,
    SCENES_FILE,
    PerceptionConfig,
    perception_scene,
    read_perception_set,
    render_perception_frames,
    through_dataset_codecs,
    write_perception_set,
)
from pipeline.sim.render import SharedRenderer
from pipeline.sim.scene import Scene
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.demo import episode_rngs
from pipeline.teleop.operator import home_pose


def _scenes(world_config, n):
    return [perception_scene(world_config, 3, i) for i in range(n)]


def test_a_shared_renderer_draws_every_scene_pixel_for_pixel_like_its_own_renderer(world_config, teleop_config):
    scenes = _scenes(world_config, 4) + [Scene.nominal(len(world_config.rack.notes))]
    own = []
    for scene in scenes:
        with ChimeWorld(world_config, scene) as world:
            world.reset(home_pose(teleop_config))
            own.append(world.render())
    shared = render_perception_frames(world_config, teleop_config, scenes)
    assert shared.shape == (5, world_config.camera.height, world_config.camera.width, 3)
    assert all(np.array_equal(a, b) for a, b in zip(own, shared))
    assert len({a.tobytes() for a in own}) == 5  # the scenes differ on screen


def test_a_shared_renderer_refuses_a_model_with_other_assets(world_config):
    template = ChimeWorld(world_config, Scene.nominal(len(world_config.rack.notes))).model
    other = mujoco.MjModel.from_xml_string(
        '<mujoco><asset><texture name="t" type="2d" builtin="checker" width="8" height="8"/></asset>'
        '<worldbody><camera name="ego" pos="0 0 1"/><geom type="sphere" size="0.1"/></worldbody></mujoco>'
    )
    with SharedRenderer(template, 32, 32) as renderer:
        with pytest.raises(ValueError, match="differ from the template"):
            renderer.render(other, mujoco.MjData(other), "ego")
        with pytest.raises(ValueError, match="no camera 'nope'"):
            renderer.render(template, mujoco.MjData(template), "nope")
    with pytest.raises(RuntimeError, match="after close"):
        renderer.render(template, mujoco.MjData(template), "ego")


def test_perception_scenes_are_seeded_and_drawn_apart_from_the_collection(world_config):
    assert perception_scene(world_config, 3, 5) == perception_scene(world_config, 3, 5)
    assert perception_scene(world_config, 3, 5) != perception_scene(world_config, 4, 5)
    from pipeline.sim.scene import sample_scene

    scene_rng, _, _ = episode_rngs(3, 5)
    collected = sample_scene(world_config.rack, world_config.randomization, world_config.sound.detune_cents_max, scene_rng)
    assert collected.rack_offset_m != perception_scene(world_config, 3, 5).rack_offset_m


def test_the_codec_round_trip_keeps_the_frames_and_blurs_them_like_the_dataset(world_config, teleop_config):
    frames = render_perception_frames(world_config, teleop_config, _scenes(world_config, 3))
    coded = through_dataset_codecs(frames, "libsvtav1", 20)
    assert coded.shape == frames.shape and coded.dtype == np.uint8
    error = np.abs(coded.astype(int) - frames.astype(int))
    assert 0.3 < error.mean() < 8.0 and error.max() > 10  # lossy, but the same picture
    with pytest.raises(ValueError, match="build.vcodec"):
        through_dataset_codecs(frames, "mjpeg", 20)


def test_the_perception_set_is_written_atomically_and_read_back(world_config, teleop_config, tmp_path):
    out = tmp_path / "perception"
    card = write_perception_set(out, world_config, teleop_config, PerceptionConfig(scenes=3, seed=3), "libsvtav1", progress=False)
    assert card["scenes"] == 3 and json.loads((out / CARD_FILE).read_text()) == card
    frames, scenes = read_perception_set(out)
    assert frames.shape == (3, world_config.camera.height, world_config.camera.width, 3)
    assert [Scene.from_dict(s) for s in scenes] == _scenes(world_config, 3)
    assert not list(tmp_path.glob(".*partial"))
    again = tmp_path / "again"
    write_perception_set(again, world_config, teleop_config, PerceptionConfig(scenes=3, seed=3), "libsvtav1", progress=False)
    for name in (FRAMES_FILE, SCENES_FILE, CARD_FILE):  # same params and seed, same bytes: the card keeps no timings
        assert (again / name).read_bytes() == (out / name).read_bytes(), name
    empty = write_perception_set(tmp_path / "empty", world_config, teleop_config, PerceptionConfig(scenes=0), "libsvtav1", progress=False)
    assert empty["scenes"] == 0 and read_perception_set(tmp_path / "empty")[0].shape[0] == 0


def test_a_broken_perception_set_is_reported_with_the_file(world_config, teleop_config, tmp_path):
    out = tmp_path / "perception"
    write_perception_set(out, world_config, teleop_config, PerceptionConfig(scenes=2, seed=3), "libsvtav1", progress=False)
    (out / SCENES_FILE).write_text(json.dumps([{}]))
    with pytest.raises(ValueError, match="expected a list of 2 scene records"):
        read_perception_set(out)
    (out / SCENES_FILE).write_text("{")
    with pytest.raises(ValueError, match="scenes.json: not valid JSON"):
        read_perception_set(out)
    (out / FRAMES_FILE).unlink()
    with pytest.raises(FileNotFoundError, match="copolicy perception"):
        read_perception_set(out)
    with pytest.raises(ValueError, match="perception.scenes must be >= 0"):
        PerceptionConfig(scenes=-1)
