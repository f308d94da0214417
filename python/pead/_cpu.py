"""The x86-64 level that the native extension was built for, checked before it loads.

``scripts/setup.sh`` builds the extension for the machine's level (``scripts/cpu_level.sh``) and
writes that level beside it, in ``_native.level``. On a CPU without the level, loading the
extension would kill the process with SIGILL instead of saying why: a checkout built on an
AVX-512 machine and then used from an older one, over a shared home or a cluster's filesystem.
Every level gives the same trajectories bit for bit, so only the speed differs.
"""

from __future__ import annotations

from pathlib import Path

LEVEL_FILE = Path(__file__).with_name("_native.level")

#: The /proc/cpuinfo flags of each level's features above the portable x86-64 (v2's SSE4 etc.
#: are left out: a v3 CPU has them).
_V3 = ("avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "movbe")
FLAGS = {"x86-64-v3": _V3, "x86-64-v4": (*_V3, "avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl")}

REBUILD = "rebuild it on this machine with `bash scripts/setup.sh` (or `PEAD_TARGET_CPU= bash scripts/setup.sh` for a build that runs on any x86-64)"


def cpu_flags(cpuinfo: Path) -> set[str] | None:
    """The CPU's feature flags from a /proc/cpuinfo-style file; None where there is none."""
    try:
        text = cpuinfo.read_text()
    except OSError:
        return None
    for line in text.splitlines():
        if line.startswith("flags"):
            return set(line.partition(":")[2].split())
    return None


def check(level_file: Path = LEVEL_FILE, cpuinfo: Path = Path("/proc/cpuinfo")) -> None:
    """Raises ImportError naming the level and the missing flags if this CPU cannot run the build."""
    try:
        level = level_file.read_text().strip()
    except OSError:
        return  # a portable build, or one made without setup.sh
    if not level:
        return
    if level not in FLAGS:
        raise ImportError(f"pead's native extension was built for an unknown CPU level {level!r} "
                          f"({level_file}): {REBUILD}")
    flags = cpu_flags(cpuinfo)
    if flags is None:
        return  # not Linux: nothing to read, and the builds there come from setup.sh on the same machine
    missing = [f for f in FLAGS[level] if f not in flags]
    if missing:
        raise ImportError(f"pead's native extension was built for {level}, and this CPU lacks "
                          f"{', '.join(missing)}: {REBUILD}")
