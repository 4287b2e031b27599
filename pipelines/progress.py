"""Progress display for stages that take more than a second.

A stage may report how far it is with :func:`report`; nothing is shown for stages that
finish within a second, so short runs print only their final table.

Example
-------
>>> from pipelines.progress import report
>>> for i in range(3):
...     report(i + 1, 3)   # a no-op outside a displayed stage
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["report", "stage_progress"]

DELAY_S = 1.0
_current = threading.local()


def report(done: float, total: float | None = None) -> None:
    """Tell the display how far the current stage is (units of your choice)."""
    bar = getattr(_current, "bar", None)
    if bar is not None:
        bar.update(done, total)


class _Bar:
    def __init__(self, console, label: str):
        self.console = console
        self.label = label
        self.progress = None
        self.task = None
        self.done, self.total = 0.0, None
        self.lock = threading.Lock()

    def start(self) -> None:
        from rich.progress import (
            BarColumn,
            Progress,
            SpinnerColumn,
            TaskProgressColumn,
            TextColumn,
            TimeElapsedColumn,
        )

        with self.lock:
            self.progress = Progress(
                SpinnerColumn(),
                TextColumn("{task.description}"),
                BarColumn(),
                TaskProgressColumn(),
                TimeElapsedColumn(),
                console=self.console,
                transient=True,
            )
            self.task = self.progress.add_task(self.label, total=self.total, completed=self.done)
            self.progress.start()

    def update(self, done: float, total: float | None) -> None:
        with self.lock:
            self.done, self.total = done, total if total is not None else self.total
            if self.progress is not None:
                self.progress.update(self.task, completed=self.done, total=self.total)

    def stop(self) -> None:
        with self.lock:
            if self.progress is not None:
                self.progress.stop()


@contextmanager
def stage_progress(console, label: str) -> Iterator[None]:
    """Show a progress line for `label` if the block lasts more than a second."""
    if console is None or not console.is_terminal:  # logs get the final table only
        yield
        return
    bar = _Bar(console, label)
    timer = threading.Timer(DELAY_S, bar.start)
    timer.daemon = True
    _current.bar = bar
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        timer.join()
        bar.stop()
        _current.bar = None
