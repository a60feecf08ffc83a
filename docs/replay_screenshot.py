"""Screenshot of ``tactile replay`` for the README: the viewer in headless mode, at one iteration.

    python docs/replay_screenshot.py recordings/ellipse.mcap docs/replay-ellipse.png --iteration 270

It writes the replay's ``.rrd`` (``tactile replay --save``) and its blueprint to a temporary
folder, starts a headless rerun viewer, opens both, moves the time cursor to the iteration and
saves the screenshot. It needs a graphics adapter; without a GPU, Mesa's software Vulkan
(lavapipe) works: ``VK_ICD_FILENAMES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json``.
Uses ``rerun.experimental.ViewerClient`` (rerun 0.41; experimental, may change).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("recording")
    ap.add_argument("png")
    ap.add_argument("--iteration", type=int, default=None, help="time cursor (default: the last iteration)")
    ap.add_argument("--port", type=int, default=9799)
    ap.add_argument("--settle-s", type=float, default=8.0, help="seconds to let the viewer draw before the shot")
    args = ap.parse_args()

    import rerun as rr
    import rerun.blueprint as rrb
    from rerun.experimental import ViewerClient

    from tactile_cli.recording import read_recording
    from tactile_cli.views.replay import APPLICATION_ID, log_recording
    from tactile_cli.views.replay_layout import blueprint

    with tempfile.TemporaryDirectory() as tmp:
        rrd, rbl = Path(tmp) / "replay.rrd", Path(tmp) / "layout.rbl"
        subprocess.run([sys.executable, "-m", "tactile_cli", "replay", args.recording, "--save", str(rrd)], check=True)
        scratch = rr.RecordingStream(APPLICATION_ID)  # the layout is sized from a logged replay
        scratch.memory_recording()
        layout = blueprint(log_recording(scratch, read_recording(args.recording)))
        layout.time_panel = rrb.TimePanel(timeline="iteration", state="collapsed", play_state="paused")
        layout.save(APPLICATION_ID, str(rbl))
        os.environ.setdefault("XDG_RUNTIME_DIR", tmp)
        viewer = ViewerClient.spawn(headless=True, port=args.port, hide_welcome_screen=True)
        try:
            viewer.open([str(rrd), str(rbl)])
            time.sleep(2.0)
            rec = viewer.get_state().recordings[0]
            viewer.set_location(rec.location)  # the recording, not the catalog
            time.sleep(2.0)
            last = next(t.end for t in rec.timelines if t.name == "iteration")
            viewer.set_time("iteration", sequence=last if args.iteration is None else args.iteration,
                            play_state="paused", recording=rec.store_id)
            time.sleep(args.settle_s)
            viewer.save_screenshot(str(Path(args.png).resolve()))
        finally:
            viewer.quit()
    print(f"{args.recording} -> {args.png}")


if __name__ == "__main__":
    main()
