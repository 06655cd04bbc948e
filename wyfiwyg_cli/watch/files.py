"""Which shot files a save touched, from watchfiles (inotify on Linux, FSEvents, ReadDirectoryChanges).

The folders are watched, not the files: an editor that saves by writing a new file and renaming it over
the old one (vim, most IDEs) replaces the file watched, and a watch on the file would see nothing more.
A file given as a symlink is watched where the link is (it may be pointed elsewhere) and where it
points: an edit through the link, or a save that replaces what it points to, changes the target."""

from __future__ import annotations

import os
import threading
from collections.abc import Callable


def watch_files(files: list[str], on_change: Callable[[int], None], stop: threading.Event) -> None:
    """Call `on_change(i)` for file `i` each time a save changes it, until `stop` is set."""
    import watchfiles

    where: dict[str, list[int]] = {}
    for i, f in enumerate(files):
        folder, name = os.path.split(os.path.abspath(f))
        for path in {os.path.join(os.path.realpath(folder), name), os.path.realpath(f)}:
            if os.path.isdir(os.path.dirname(path)):  # (a dangling link's target may have no folder)
                where.setdefault(path, []).append(i)
    folders = sorted({os.path.dirname(p) for p in where})
    # step: how long a burst of changes may pause before it is one save (a rename, a write, a touch).
    for changes in watchfiles.watch(*folders, watch_filter=lambda _change, path: path in where, step=30,
                                    stop_event=stop, recursive=False, raise_interrupt=False):
        for index in sorted({i for _, path in changes for i in where[path]}):
            on_change(index)
