"""Headless filmstrips through PyBullet's TinyRenderer, tiled with matplotlib (Agg), and
animated GIFs of the same frames (Pillow, which matplotlib already requires)."""

from __future__ import annotations

import numpy as np

FRAME_W, FRAME_H = 240, 240


def camera_frame(
    client, target, height_m: float = 0.573, yaw: float = 60.0, pitch: float = -15.0
) -> np.ndarray:
    """One RGB frame (H, W, 3) uint8 of a camera orbiting ``target`` (the torso position).

    The camera stands 1.6 robot heights away and aims a fifth of the height below the torso, so
    a 0.57 m NAO and a 1.83 m humanoid both fill the frame head to feet.
    """
    if not (isinstance(height_m, (int, float)) and 0.05 <= height_m <= 5.0):
        raise ValueError(f"height_m must be a robot height in [0.05, 5] m, got {height_m!r}")
    view = client.computeViewMatrixFromYawPitchRoll(
        cameraTargetPosition=[target[0], target[1], target[2] - 0.2 * height_m],
        distance=1.6 * height_m,
        yaw=yaw,
        pitch=pitch,
        roll=0.0,
        upAxisIndex=2,
    )
    proj = client.computeProjectionMatrixFOV(
        fov=50.0, aspect=FRAME_W / FRAME_H, nearVal=0.05, farVal=20.0 * height_m
    )
    _, _, rgba, _, _ = client.getCameraImage(
        FRAME_W, FRAME_H, view, proj, renderer=client.ER_TINY_RENDERER
    )
    return np.asarray(rgba, dtype=np.uint8).reshape(FRAME_H, FRAME_W, 4)[:, :, :3]


def save_filmstrip(frames: list, path: str, title: str = "", columns: int = 6) -> None:
    """Tile ``frames`` [(t, image), ...] into one PNG at ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not frames:
        raise ValueError("no frames to render (the trial ended before the first frame)")
    rows = -(-len(frames) // columns)
    fig, axes = plt.subplots(
        rows, columns, figsize=(2.0 * columns, 2.1 * rows + 0.4), squeeze=False
    )
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (t, image) in zip(axes.ravel(), frames):
        ax.imshow(image)
        ax.set_title(f"t = {t:.2f} s", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


GIF_PERIOD_S = 0.1  # animation frame interval (at least)
MAX_GIF_FRAMES = 200  # longer walks space their frames out to this many
GIF_COLOURS = 64  # palette size per frame: keeps a 20 s walk near 1-2 MB


def gif_period(duration_s: float) -> float:
    """The frame interval of an animation of a ``duration_s`` walk."""
    return max(GIF_PERIOD_S, duration_s / MAX_GIF_FRAMES)


def save_gif(frames: list, path: str, period_s: float) -> None:
    """Write ``frames`` [(t, image, x), ...] as an animated GIF at ``path``, played in real time,
    each frame captioned with its time and the torso's forward position x."""
    from PIL import Image, ImageDraw

    if not frames:
        raise ValueError("no frames to animate (the trial ended before the first frame)")
    images = []
    for t, image, x in frames:
        frame = Image.fromarray(image)
        ImageDraw.Draw(frame).text((6, 4), f"t = {t:5.1f} s   x = {x:5.2f} m", fill=(0, 0, 0))
        images.append(frame.convert("P", palette=Image.Palette.ADAPTIVE, colors=GIF_COLOURS))
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=max(20, int(round(1000 * period_s))),
        loop=0,
        optimize=True,
    )
