"""qarm's state file: where the robot is, kept across a restart of the module (issue 14).

Each new configuration is written before it is published, and read when the module starts. A
file rather than the module's own latched poster: the poster dies with the process that held it,
the file does not; the run directory (`IMAP_RUN_DIR`, made by `imap up`) dies with the graph, so
a new graph starts at its start configuration.
"""
from __future__ import annotations

import json
import os

import numpy as np


def state_path(m) -> str:
    if m.params.state_file or "IMAP_RUN_DIR" not in os.environ:
        return m.params.state_file
    return os.path.join(os.environ["IMAP_RUN_DIR"], f"{m.module.name}.json")


def saved_state(robot, path: str):
    """The configuration a previous run of this instance wrote, or None."""
    try:
        with open(path) as f:
            saved = json.load(f)
        q = np.array(saved["position"], dtype=float)
        if list(saved["name"]) != list(robot.names) or q.shape != (len(robot.names),) \
                or not np.all(np.isfinite(q)):
            return None
        return q
    except (OSError, ValueError, KeyError, TypeError):
        return None


def save_state(ids) -> None:
    """Write the configuration if it changed (atomic: a kill never leaves half a file)."""
    if not ids.state_file or np.array_equal(ids.q, ids.saved):
        return
    tmp = ids.state_file + ".tmp"
    with open(tmp, "w") as f:
        json.dump({"name": list(ids.robot.names), "position": ids.q.tolist()}, f)
    os.replace(tmp, ids.state_file)
    ids.saved = ids.q.copy()
