"""What benchmark reports say about where they ran."""

from __future__ import annotations

import os
import platform


def machine() -> str:
    """The CPU's model name and core count, for the headers of benchmark tables."""
    name = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            lines = [line for line in f if line.startswith("model name")]
        name = lines[0].split(":", 1)[1].strip()
    except (OSError, IndexError):
        pass
    return f"{name}, {os.cpu_count()} cores"
