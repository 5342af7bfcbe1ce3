"""MAVProxy, headless, against the real SITL and flight controller: it connects, downloads the
parameters, changes a gain with `param set`, and its `attitude` command moves beta_r.
(MAVProxy always exits 1 when its stdin ends; it is judged by what it printed and did.)"""

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.sitl_harness import finish, free_instance, free_ports, start_fc, start_sitl

_BESIDE = Path(sys.executable).parent / "mavproxy.py"  # a venv's scripts need not be on PATH
MAVPROXY = str(_BESIDE) if _BESIDE.exists() else shutil.which("mavproxy.py")
pytestmark = pytest.mark.skipif(MAVPROXY is None, reason="MAVProxy is not installed "
                                "(the README's test command installs it)")

COMMANDS = [(8, "param fetch"), (4, "param show KP_BETA"), (0, "param set KP_BETA 95"),
            (2, "param show KP_BETA"), (0, "attitude 0.999048 0 0.043619 0 0.5"), (3, "exit")]


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mavproxy")
    hil, truth = free_ports(2)
    instance = free_instance()
    fc = start_fc(hil, "--instance", str(instance), "--initial-brakes=-0.41,-0.21",
                  "--idle-exit", "3", "--stats", str(tmp / "fc.json"))
    sitl = start_sitl(hil, truth, "--speed", "1", "--duration", "40")
    proxy = subprocess.Popen([MAVPROXY, f"--master=udpin:127.0.0.1:{14550 + 10 * instance}",
                              f"--state-basedir={tmp}", f"--logfile={tmp / 'mav.tlog'}",
                              "--nowait"], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, env={"HOME": str(tmp),
                                                                       "PATH": "/usr/bin:/bin"})
    for pause, command in COMMANDS:
        time.sleep(pause)
        proxy.stdin.write(command + "\n")
        proxy.stdin.flush()
    output, _ = proxy.communicate(timeout=60)
    finish(sitl, timeout=120)
    finish(fc, timeout=60)
    return output, json.loads((tmp / "fc.json").read_text())


def test_mavproxy_downloads_every_parameter(session):
    output, fc = session
    assert f"Received {len(fc['parameters'])} parameters" in output


def test_mavproxy_param_set_changes_the_gain(session):
    output, fc = session
    assert "KP_BETA          95.0" in output
    assert fc["parameters"]["KP_BETA"] == 95.0


def test_mavproxy_attitude_command_moves_beta_r(session):
    assert session[1]["reference_deg"][1] == pytest.approx(5.0, abs=1e-3)
