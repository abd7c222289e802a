"""`imap view BAG [--rrd OUT] [--spawn] [--diff REPORT]`: a recorded run as a rerun recording (.rrd,
headless), then with --spawn opened in the rerun viewer when there is a display. convert.py says
what is shown where; --diff adds the replies a re-issue found changed beside the recorded ones
(diff.py)."""
from __future__ import annotations

import os
import subprocess
import sys
import time

import rerun as rr

from . import diff
from .convert import Converter, read

APP_ID = "imap"


def run(args) -> int:
    out = args.rrd or os.path.splitext(args.bag)[0] + ".rrd"
    start = time.monotonic()
    try:
        messages = read(args.bag)      # before the .rrd is opened: a bad bag leaves no file
        rec = rr.RecordingStream(APP_ID)
        rec.set_log_time_enabled(False)   # the bag's time only
        rec.set_log_tick_enabled(False)
        rec.save(out)
        converter = Converter(rec)
        converter.run(messages)
        if getattr(args, "diff", None):
            print(f"imap view: {diff.log(converter, args.bag, args.diff)} changed replies of {args.diff}")
        rec.flush()
        rec.disconnect()
    except (OSError, ValueError, KeyError) as e:
        print(f"imap view: {e}", file=sys.stderr)
        return 2
    print(f"imap view: {out} ({os.path.getsize(out) / 1e6:.1f} MB, {time.monotonic() - start:.1f} s)")
    if args.spawn:
        spawn(out)
    return 0


def spawn(rrd: str) -> None:
    """The rerun viewer on `rrd`, detached; only a note when there is no display to show it on."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        print("imap view: no display for a live viewer (DISPLAY, WAYLAND_DISPLAY unset)", file=sys.stderr)
        return
    subprocess.Popen([sys.executable, "-m", "rerun", rrd], start_new_session=True,
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
