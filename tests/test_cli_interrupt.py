"""Ctrl-C gives the CLI's one line wherever it lands, inside a compiled (numba) call too, where
it comes out of the call as a SystemError with the KeyboardInterrupt as its cause."""

from __future__ import annotations

import os
import random
import re
import signal
import subprocess
import sys
import time

import pytest

from pma_gym.model import fast

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LINE = "pma-gym excite: interrupted; an unfinished output folder is not kept"

# The real entry point, with the command's work replaced by a tight loop of compiled env steps
# (about a third of the interrupts land inside the compiled step); `interrupted` reports on stdout
# which exception the top-level handler got, so that the test knows the compiled path was hit.
DRIVER = """
import sys
import gymnasium as gym
import numpy as np
import pma_gym
import pma_gym.apps.cli as cli
import pma_gym.apps.identify as commands

env = gym.make("pma_gym/PMAJoint-v0")
action = np.zeros(1, dtype=np.float32)

def tight_loop(args):
    env.reset()  # the last interrupt may have come between an episode's end and its reset
    print("looping", flush=True)
    while True:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()

def reporting(exc, check=cli.interrupted):
    print("caught", type(exc).__name__, flush=True)
    return check(exc)

commands.run_excite, cli.interrupted = tight_loop, reporting
while True:
    print("rc", cli.main(["excite"]), flush=True)
"""


def _read_until(stream, prefix: str) -> str:
    for line in stream:
        if line.startswith(prefix):
            return line.strip()
    raise AssertionError(f"the driver ended before printing {prefix!r}")


@pytest.mark.skipif(not fast.HAVE_NUMBA, reason="numba not installed")
def test_ctrl_c_inside_compiled_calls_gives_the_one_line():
    n = 60
    proc = subprocess.Popen([sys.executable, "-c", DRIVER], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ, PYTHONPATH=ROOT))
    rng = random.Random(0)
    caught, ended = [], None
    try:
        for _ in range(n):
            _read_until(proc.stdout, "looping")
            time.sleep(rng.uniform(0.002, 0.02))  # somewhere in the loop
            proc.send_signal(signal.SIGINT)
            caught.append(_read_until(proc.stdout, "caught"))
            assert _read_until(proc.stdout, "rc") == "rc 130"
    except AssertionError as exc:
        ended = exc
    finally:
        proc.kill()
        err = proc.communicate(timeout=60)[1]
    assert ended is None, f"{ended}; stderr: {err[-3000:]}"
    assert "caught SystemError" in caught  # the premise: some interrupts landed in compiled code
    lines = err.strip().splitlines()
    assert lines == [LINE] * n, err[-2000:]


STARTER = """
import sys
from pma_gym_cli import main
sys.argv = ["pma-gym", "reproduce", "--help"]
sys.stderr.write("ready\\n")
sys.stderr.flush()
sys.exit(main())
"""


def test_ctrl_c_while_the_package_imports_gives_one_line():
    """The entry point catches an interrupt that lands in the package's own imports (gymnasium,
    numba, numpy: a second or so), which no handler inside the package could."""
    rng = random.Random(0)
    during = 0
    for _ in range(8):
        proc = subprocess.Popen([sys.executable, "-c", STARTER], cwd=ROOT, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        assert proc.stderr.readline() == "ready\n"
        time.sleep(rng.uniform(0.0, 0.3))
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
        assert "Traceback" not in err, err
        if proc.returncode == 130:
            lines = err.strip().splitlines()
            one = (r"pma-gym: interrupted while starting; nothing was written|"
                   r"pma-gym( reproduce)?: interrupted; an unfinished output folder is not kept")
            assert len(lines) == 1 and re.fullmatch(one, lines[0]), err
            during += "while starting" in err
        else:
            assert proc.returncode == 0 and "usage: pma-gym reproduce" in out
    assert during > 0  # the premise: some interrupts landed in the imports
