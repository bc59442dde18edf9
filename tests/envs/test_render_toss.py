"""scripts/render_toss.py at a tiny size: it writes a GIF and PNG frames."""

import importlib.util
from pathlib import Path

from PIL import Image

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "render_toss.py"


def _load():
    spec = importlib.util.spec_from_file_location("render_toss", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_render_toss_writes_gif_and_frames(tmp_path):
    script = _load()
    gif = tmp_path / "toss.gif"
    script.main(["--beta", "0.3", "--gamma", "0.0", "--z-drop", "2", "--theta", "0.2",
                 "--out", str(gif), "--fps", "10", "--max-frames", "20"])
    with Image.open(gif) as im:
        assert im.n_frames > 2
    frames = tmp_path / "frames"
    script.main(["--z-drop", "1.5", "--out", str(frames), "--fps", "5", "--max-frames", "8"])
    assert 8 <= len(list(frames.glob("frame_*.png"))) <= 8 + 5
