"""The progress display of long runs (``Campaign.run(progress=True)``).

The Rust side only counts: it builds ``Progress(name, total)`` when the run starts, calls
``update(done, total)`` about every 100 ms while the runs go (GIL taken for the call only)
and ``close(done, total)`` once at the end, also after Ctrl-C or an error. The display is
tqdm when importable, else one line on stderr rewritten in place::

    yaw180_seeds: 12/20 runs (60 %)
"""

import importlib
import sys
import typing as _t


class Progress:
    """A progress display of ``total`` runs named ``name``."""

    def __init__(self, name: str, total: int) -> None:
        self.name = name
        self.total = total
        self.shown = 0
        self.bar: _t.Optional[_t.Any] = None
        try:
            tqdm = importlib.import_module("tqdm")
        except ImportError:
            self._line(0, end=False)
        else:
            self.bar = tqdm.tqdm(total=total, desc=name, unit="run")

    def _line(self, done: int, end: bool) -> None:
        pct = 100.0 if self.total == 0 else 100.0 * done / self.total
        tail = "\n" if end else ""
        sys.stderr.write(f"\r{self.name}: {done}/{self.total} runs ({pct:.0f} %){tail}")
        sys.stderr.flush()

    def update(self, done: int, total: int) -> None:
        """``done`` of ``total`` runs finished."""
        self.total = total
        if done == self.shown:
            return
        if self.bar is not None:
            self.bar.update(done - self.shown)
        else:
            self._line(done, end=False)
        self.shown = done

    def close(self, done: int, total: int) -> None:
        """The run is over (finished, stopped or failed) with ``done`` of ``total`` runs."""
        self.total = total
        if self.bar is not None:
            if done > self.shown:
                self.bar.update(done - self.shown)
            self.bar.close()
        elif done != self.shown:
            self._line(done, end=True)
        else:
            sys.stderr.write("\n")
            sys.stderr.flush()
        self.shown = done
