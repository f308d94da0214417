"""pead._cpu: a build for a CPU level this machine lacks is refused at import with the level
and the missing flags named, where loading it would die of SIGILL; a portable build, a build
for a level the CPU has, or a machine without /proc/cpuinfo pass."""

import pytest

from pead import _cpu

V3 = "fpu sse sse2 ssse3 sse4_1 sse4_2 popcnt avx avx2 bmi1 bmi2 f16c fma movbe xsave"


def _files(tmp_path, level, flags):
    level_file, cpuinfo = tmp_path / "_native.level", tmp_path / "cpuinfo"
    if level is not None:
        level_file.write_text(level + "\n")
    if flags is not None:
        cpuinfo.write_text(f"processor\t: 0\nflags\t\t: {flags}\n\nprocessor\t: 1\nflags\t\t: {flags}\n")
    return level_file, cpuinfo


def test_a_v4_build_on_a_v3_cpu_is_refused_naming_the_level_and_the_missing_flags(tmp_path):
    with pytest.raises(ImportError, match=r"x86-64-v4.*lacks avx512f, avx512bw, avx512cd, avx512dq, avx512vl.*setup\.sh"):
        _cpu.check(*_files(tmp_path, "x86-64-v4", V3))


def test_a_v3_build_on_a_cpu_without_avx2_is_refused(tmp_path):
    with pytest.raises(ImportError, match=r"x86-64-v3.*lacks avx, avx2, bmi1, bmi2, f16c, fma, movbe"):
        _cpu.check(*_files(tmp_path, "x86-64-v3", "fpu sse sse2 ssse3 sse4_1 sse4_2 popcnt"))


@pytest.mark.parametrize("level, flags", [
    ("x86-64-v3", V3),                                                          # the level it has
    ("x86-64-v4", V3 + " avx512f avx512bw avx512cd avx512dq avx512vl"),
    (None, "fpu sse sse2"),                                                     # a portable build: no file
    ("", "fpu sse sse2"),                                                       # setup.sh's portable build
    ("x86-64-v4", None),                                                        # no /proc/cpuinfo to read
])
def test_builds_this_cpu_can_run_load(tmp_path, level, flags):
    _cpu.check(*_files(tmp_path, level, flags))


def test_an_unknown_level_is_refused_by_name(tmp_path):
    with pytest.raises(ImportError, match="unknown CPU level 'x86-64-v9'"):
        _cpu.check(*_files(tmp_path, "x86-64-v9", V3))


def test_the_shipped_check_passes_on_this_machine():
    """Whatever setup.sh built here runs here (the suite imported pead to get this far)."""
    _cpu.check()
