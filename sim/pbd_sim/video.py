"""Headless video of a plant run: MuJoCo's offscreen renderer (EGL where there is no display)
at a chosen frame rate, size and camera, encoded to MP4 (H.264) by the ffmpeg that
``imageio-ffmpeg`` ships. A frame is rendered whenever simulated time reaches the next frame
time (frame ``k`` on the first tick at or after ``k / fps``; the plant calls its hooks after
each step, so a run of ``T`` seconds has ``floor(T fps) + 1`` frames: the first tick's, then one
each ``1 / fps`` up to ``T``),
and the lockstep loop is slowed by the rendering alone."""

from __future__ import annotations

import math
import os

#: bounds of what a recording may ask for
MAX_FPS = 120.0
MAX_WIDTH, MAX_HEIGHT = 3840, 2160

#: the default free camera: the task area (both hands, the tubes, the pedestal) from the front
DEFAULT_VIEW = {"lookat": (0.45, 0.05, 1.0), "distance": 1.5, "azimuth": 210.0, "elevation": -25.0}


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def use_egl_without_display() -> None:
    """Selects EGL for MuJoCo's offscreen renderer when there is no display (MuJoCo reads
    ``MUJOCO_GL`` once, when it is imported: call this first)."""
    if not has_display():
        os.environ.setdefault("MUJOCO_GL", "egl")


def parse_size(text: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` (even numbers for H.264, at most 3840x2160)."""
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"video size {text!r}: expected WIDTHxHEIGHT, e.g. 640x480") from None
    if not (16 <= w <= MAX_WIDTH and 16 <= h <= MAX_HEIGHT) or w % 2 or h % 2:
        raise ValueError(f"video size {text!r}: even numbers, 16..{MAX_WIDTH} x 16..{MAX_HEIGHT}")
    return w, h


class VideoRecorder:
    """A plant hook (``hook(plant, cmd)`` every tick) writing an MP4 of the run to ``path``;
    ``camera``: a camera of the model by name (default: :data:`DEFAULT_VIEW`). Call
    :meth:`close` at the end (the file is complete only then); :attr:`frames` counts what was
    written."""

    def __init__(self, plant, path: str, fps: float = 30.0, size: tuple[int, int] = (640, 480),
                 camera: str | None = None):
        import imageio_ffmpeg
        import mujoco

        if not (math.isfinite(fps) and 1.0 <= fps <= MAX_FPS):
            raise ValueError(f"video fps {fps!r}: must be in [1, {MAX_FPS:g}]")
        w, h = size
        model = plant.model
        if camera is not None:
            if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
                raise ValueError(f"video camera {camera!r}: no such camera in the model")
            self.camera: object = camera
        else:
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.lookat[:] = DEFAULT_VIEW["lookat"]
            cam.distance, cam.azimuth, cam.elevation = (DEFAULT_VIEW[k] for k in ("distance", "azimuth", "elevation"))
            self.camera = cam
        # the offscreen buffer must hold the frame
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, w)
        model.vis.global_.offheight = max(model.vis.global_.offheight, h)
        try:
            self.renderer = mujoco.Renderer(model, h, w)
        except Exception as e:  # noqa: BLE001 - MuJoCo raises plain exceptions for GL failures
            raise RuntimeError(f"offscreen rendering is not available ({e}); without a display set "
                               "MUJOCO_GL=egl before starting Python") from e
        # the first render compiles the GL state (hundreds of ms): done here, before the
        # lockstep loop (a controller takes a long silence of its plant for a fault)
        self.renderer.update_scene(plant.data, camera=self.camera)
        self.renderer.render()
        self.path, self.fps = path, fps
        self.writer = imageio_ffmpeg.write_frames(path, (w, h), fps=fps, macro_block_size=1)
        self.writer.send(None)  # start the encoder
        self.frames = 0

    def __call__(self, plant, _cmd) -> None:
        if plant.time + 1e-9 >= self.frames / self.fps:
            self.renderer.update_scene(plant.data, camera=self.camera)
            self.writer.send(self.renderer.render())
            self.frames += 1

    def close(self) -> None:
        self.writer.close()
        self.renderer.close()
