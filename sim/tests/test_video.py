"""Headless video (``--record``): a hold run of ``pbd-ctrl`` with ``[plant] record`` renders
offscreen (EGL without a display) into an MP4 with one frame per ``1 / fps`` simulated
seconds; bad recording options and ``--viewer`` without a display are refused up front."""

from __future__ import annotations

import os
import subprocess
import sys

import imageio_ffmpeg
import pytest

from pbd_sim import video

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SIM = os.path.join(REPO, "sim")


def test_a_recorded_run_has_one_frame_per_period(pbd_ctrl, prefix, tmp_path):
    mp4 = tmp_path / "hold.mp4"
    cfg = tmp_path / "hold.toml"
    cfg.write_text(f'mode = "hold"\n[plant]\nduration = 1.0\nrecord = "{mp4}"\n'
                   'args = ["--record-fps", "20", "--record-size", "320x240"]\n')
    p = subprocess.run([pbd_ctrl, "run", "--config", str(cfg), "--prefix", prefix], cwd=REPO,
                       capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr[-2000:]
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(mp4))
    # 1 s simulated at 20 frames per second: a frame at each 0.05 s reached, 0.05 ... 1.0, and
    # the first tick's
    assert frames == 21 and abs(seconds - 21 / 20) < 0.06, (frames, seconds)
    reader = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(reader)
    assert tuple(meta["size"]) == (320, 240)
    first = next(reader)
    assert len(first) == 320 * 240 * 3 and len(set(first[::997])) > 5  # a rendered scene, not a blank frame
    reader.close()


def run_plant(*args, env=None):
    r = subprocess.run([sys.executable, "-m", "pbd_sim", "--duration", "0.01", "--connect-timeout", "0.1", *args],
                       cwd=SIM, capture_output=True, text=True, timeout=120, env=env)
    return r.returncode, r.stderr


@pytest.mark.parametrize("args, message", [
    (["--record", "x.mp4", "--record-size", "640x481"], "even numbers"),
    (["--record", "x.mp4", "--record-fps", "0"], "fps"),
    (["--record", "x.mp4", "--record-camera", "nowhere"], "no such camera"),
    (["--record-fps", "10"], "need --record"),
])
def test_bad_recording_options_are_refused(tmp_path, args, message):
    args = [a if a != "x.mp4" else str(tmp_path / a) for a in args]
    code, err = run_plant(*args)
    assert code == 2 and message in err, err


def test_the_viewer_without_a_display_says_so():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    code, err = run_plant("--viewer", env=env)
    assert code == 2 and "needs a display" in err and "--record" in err, err


def test_size_parsing():
    assert video.parse_size("640x480") == (640, 480)
    for bad in ("640", "640x480x2", "0x0", "7x8", "4000x4000"):
        with pytest.raises(ValueError):
            video.parse_size(bad)
