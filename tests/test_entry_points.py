"""The command runs the same way as ``lowdisc`` and as ``python -m lowdisc``."""

import subprocess
import sys


def test_python_dash_m_lowdisc_is_the_lowdisc_command():
    done = subprocess.run([sys.executable, "-m", "lowdisc", "--help"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    for command in ("study", "sequences", "info"):
        assert command in done.stdout
    bad = subprocess.run([sys.executable, "-m", "lowdisc", "study", "--parts", "nope"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "unknown part 'nope'" in bad.stderr, bad.stderr
