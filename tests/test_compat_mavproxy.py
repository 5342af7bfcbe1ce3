"""MAVProxy, headless, against the real SITL and flight controller: it connects, downloads the
parameters (the SITL's SIM_* among them, relayed by the flight controller), changes a gain and
the wind with `param set`, and with our module (gcs_tools/mavproxy_autogyro.py) lists and
selects the modes and sets beta_r in degrees; its own `attitude` command moves beta_r too. No
false fence breach, the mode shown by name, ATTITUDE's body rates from the estimate.
(MAVProxy always exits 1 when its stdin ends; it is judged by what it printed and did.)"""

import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.sitl_harness import ROOT, finish, free_ports, start_fc, start_sitl

_BESIDE = Path(sys.executable).parent / "mavproxy.py"  # a venv's scripts need not be on PATH
MAVPROXY = str(_BESIDE) if _BESIDE.exists() else shutil.which("mavproxy.py")
pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(MAVPROXY is None, reason="MAVProxy is not installed "
                                 "(the README's test command installs it)")]

COMMANDS = [(8, "param fetch"), (4, "param show KP_BETA"), (0, "param set KP_BETA 95"),
            (2, "param show KP_BETA"), (0, "param set SIM_WIND_SPD 11"),
            (2, "param show SIM_WIND_SPD"), (0, "module load gcs_tools.mavproxy_autogyro"),
            (3, "mode"), (0, "mode ATTITUDE"), (2, "pitch 6"), (3, "status ATTITUDE"),
            (0, "attitude 0.999048 0 0.043619 0 0.5"), (3, "link"), (1, "exit")]


def mavproxy(port: int, tmp: Path, *args: str) -> subprocess.Popen:
    """MAVProxy listening on UDP `port`, this repository importable (for our module)."""
    return subprocess.Popen([MAVPROXY, f"--master=udpin:127.0.0.1:{port}",
                             f"--state-basedir={tmp}", f"--logfile={tmp / 'mav.tlog'}",
                             "--nowait", *args], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env={"HOME": str(tmp), "PATH": "/usr/bin:/bin",
                                 "PYTHONPATH": str(ROOT)})


def feed(proxy: subprocess.Popen, commands, timeout: float = 60.0) -> str:
    for pause, command in commands:
        time.sleep(pause)
        proxy.stdin.write(command + "\n")
        proxy.stdin.flush()
    output, _ = proxy.communicate(timeout=timeout)
    return output


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mavproxy")
    hil, truth, station = free_ports(3)
    fc = start_fc(hil, "--gcs-port", str(station), "--idle-exit", "3", "--stats",
                  str(tmp / "fc.json"))
    sitl = start_sitl(hil, truth, "--speed", "1", "--duration", "30")
    output = feed(mavproxy(station, tmp), COMMANDS)
    finish(sitl, timeout=240)
    _, fc_err = finish(fc, timeout=60)
    return output, json.loads((tmp / "fc.json").read_text()), fc_err


def test_mavproxy_counts_no_lost_frames(session):
    """MAVProxy counts lost frames by the gaps in each component's sequence numbers; on the
    loopback none are lost (the flight controller's and the relayed winch's frames)."""
    link = re.search(r"link \S+ \S+ \((\d+) packets, .*?, (\d+) lost, ([\d.]+)% loss", session[0])
    assert link, session[0]
    packets, lost, _ = link.groups()
    assert int(packets) > 500 and int(lost) == 0, link.group(0)


def test_mavproxy_downloads_every_parameter_the_sitls_included(session):
    output, fc, _ = session
    assert f"Received {len(fc['parameters']) + len(fc['sim_parameters'])} parameters" in output
    assert set(fc["sim_parameters"]) == {"SIM_WIND_SPD", "SIM_WIND_DIR", "SIM_WIND_SHEAR",
                                         "SIM_TETHER_FAIL"}


def test_mavproxy_param_set_changes_the_gain_and_the_wind(session):
    output, fc, _ = session
    assert "KP_BETA          95.0" in output
    assert fc["parameters"]["KP_BETA"] == 95.0
    assert re.search(r"SIM_WIND_SPD\s+11\.0", output), output
    assert fc["sim_parameters"]["SIM_WIND_SPD"] == 11.0


def test_mavproxy_lists_and_selects_the_modes_by_name(session):
    output = session[0]
    assert "autogyro: modes ATTITUDE" in output
    assert "Available modes:  ATTITUDE" in output
    assert "DO_SET_MODE: ACCEPTED" in output or "Got COMMAND_ACK: DO_SET_MODE" in output
    assert "Mode ATTITUDE" in output or "ATTITUDE>" in output
    assert "No mode mapping available" not in output


def test_no_false_fence_breach_and_body_rates_from_the_estimate(session):
    output = session[0]
    assert "fence breach" not in output
    rates = re.search(r"rollspeed : (\S+), pitchspeed : (\S+), yawspeed : (\S+)", output)
    assert rates, output
    assert any(float(r.rstrip(",}")) != 0.0 for r in rates.groups())


def test_the_pitch_command_and_mavproxys_attitude_move_beta_r(session):
    output, fc, fc_err = session
    assert "autogyro: pitch reference 6.00 deg active" in output
    assert fc["reference_deg"][1] == pytest.approx(5.0, abs=1e-3)  # `attitude` came last
    assert "warning" not in fc_err  # the trim's brakes came from the SITL
