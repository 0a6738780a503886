import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from robots.render import FRAME_H, FRAME_W, camera_frame


@pytest.mark.parametrize("height", [0.0, -1.0, 9.0, float("nan"), "1.8"])
def test_camera_frame_refuses_a_height_that_is_no_robot_height(height):
    with pytest.raises(ValueError, match="height_m must be a robot height in"):
        camera_frame(None, (0.0, 0.0, 1.0), height)


def test_camera_frame_renders_headless_at_any_robot_size():
    c = BulletClient(pybullet.DIRECT)
    try:
        c.createMultiBody(0, c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[5, 5, 0.01]))
        for height in (0.573, 1.83):
            frame = camera_frame(c, (0.0, 0.0, 0.6 * height), height)
            assert frame.shape == (FRAME_H, FRAME_W, 3) and frame.std() > 0  # not a blank image
    finally:
        c.disconnect()


def test_a_trial_writes_an_animated_gif_in_real_time(tmp_path):
    from PIL import Image

    from robots import TrialSpec, run_trial
    from robots.render import gif_period

    path = tmp_path / "walk.gif"
    run_trial(TrialSpec(params=(0.4, 0.3, 0.6), duration_s=1.0, animate=str(path)))
    gif = Image.open(path)
    assert gif.n_frames == 10 and gif.info["duration"] == 100
    assert path.stat().st_size < 3_000_000
    assert gif_period(600.0) == 3.0  # long walks: at most 200 frames


def test_an_empty_animation_is_refused(tmp_path):
    from robots.render import save_gif

    with pytest.raises(ValueError, match="no frames to animate"):
        save_gif([], str(tmp_path / "x.gif"), 0.1)
