"""CPU time of child processes: the benchmarks that time a command as a user runs it (in
a process of its own) read it from ``getrusage(RUSAGE_CHILDREN)`` before and after."""

from __future__ import annotations

import resource


class ChildCPU:
    """The CPU seconds (user + system) used by the children of this process that ended
    since this object was made (a child counts once :func:`subprocess.run` or ``wait``
    has reaped it)."""

    def __init__(self) -> None:
        self.before = resource.getrusage(resource.RUSAGE_CHILDREN)

    def seconds(self) -> float:
        """CPU seconds since the start."""
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        return ((after.ru_utime - self.before.ru_utime)
                + (after.ru_stime - self.before.ru_stime))
