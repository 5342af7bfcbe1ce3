"""The flight controller's relay of DO_WINCH and INJECT_FAILURE to the SITL
(flight_controller/sitl_commands.py): which commands it takes, and a bounded wait for answers."""

from types import SimpleNamespace

from flight_controller.sitl_commands import MAX_WAITING, SitlCommands
from mavlink_io.endpoint import mavlink

WINCH, INJECT = mavlink.MAV_CMD_DO_WINCH, mavlink.MAV_CMD_INJECT_FAILURE


def _command(number, system=1, component=1):
    return SimpleNamespace(command=number, target_system=system, target_component=component,
                           param1=0, param2=0, param3=0, param4=0, param5=0, param6=0,
                           param7=0, get_msgbuf=lambda: b"")


def test_the_winch_is_reached_by_its_own_component_ours_or_all_and_failures_by_ours():
    assert all(SitlCommands.addressed(_command(WINCH, component=c), 1) for c in (0, 1, 169))
    assert not SitlCommands.addressed(_command(WINCH, component=51), 1)
    assert SitlCommands.addressed(_command(INJECT, component=1), 1)
    assert not SitlCommands.addressed(_command(INJECT, component=169), 1)
    assert not SitlCommands.addressed(_command(WINCH, system=2), 1)  # another vehicle's
    assert not SitlCommands.addressed(_command(mavlink.MAV_CMD_DO_SET_MODE), 1)


def test_a_sitl_that_never_answers_cannot_grow_the_queue():
    sent = []
    hil = SimpleNamespace(remote=("127.0.0.1", 1), send_bytes=lambda *a: sent.append(a),
                          send=sent.append,
                          mav=SimpleNamespace(command_long_encode=lambda *a: a))
    relay = SitlCommands(hil)
    for i in range(3 * MAX_WAITING):
        relay.forward(_command(INJECT), ("127.0.0.1", 1000 + i))
    assert len(sent) == 3 * MAX_WAITING and len(relay.waiting[INJECT]) == MAX_WAITING
    answer = SimpleNamespace(command=INJECT, result=mavlink.MAV_RESULT_ACCEPTED)
    assert relay.on_ack(answer) == (("127.0.0.1", 1000 + 2 * MAX_WAITING),
                                    mavlink.MAV_RESULT_ACCEPTED)  # the oldest still waiting


def test_the_winch_answers_non_numbers_and_unknown_instances_without_failing():
    """A hostile DO_WINCH (NaN or infinite instance or action) is refused, never raised."""
    from sitl.model import winch
    from sitl.model.params import WinchParams
    from sitl.winch_link import WinchCommands

    state = winch.initial(1000.0)
    for instance, action in ((float("nan"), 1.0), (float("inf"), 1.0), (2.0, 1.0),
                             (1.0, float("nan")), (1.0, float("-inf"))):
        msg = SimpleNamespace(param1=instance, param2=action, param3=5.0, param4=1.0,
                              confirmation=0, get_srcSystem=lambda: 255,
                              get_srcComponent=lambda: 190)
        after, result, why = WinchCommands().handle(msg, state, WinchParams(), True)
        assert after == state and result != mavlink.MAV_RESULT_ACCEPTED and why


def test_the_winch_frames_go_on_numbered_in_their_own_sequence_and_signed():
    """One WINCH_STATUS in several is passed on: the SITL's numbers have gaps there, so they
    are renumbered in the winch's own sequence on the station link, under the link's key."""
    from mavlink_io import signing

    key = bytes(range(32))
    sitl = mavlink.MAVLink(None, srcSystem=1, srcComponent=169)
    station_link = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    signing.enable(station_link, key)
    station = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    signing.enable(station, key)
    relay = SitlCommands(SimpleNamespace())
    received = []
    for n in range(12):
        frame = sitl.winch_status_encode(n * 1000, 1000.0 - n, 0.5, 800.0, 0, 0, 0, 0).pack(sitl)
        sitl.seq = (sitl.seq + 7) % 256  # six of every seven statuses were not passed on
        received += station.parse_buffer(relay.as_winch(sitl.parse_char(frame), station_link))
    assert [m.get_type() for m in received] == ["WINCH_STATUS"] * 12
    assert [m.get_seq() for m in received] == list(range(12))
    assert all(m.get_srcSystem() == 1 and m.get_srcComponent() == 169 for m in received)
    assert [m.line_length for m in received] == [1000.0 - n for n in range(12)]
    assert signing.refused(station) == 0 and all(m.get_signed() for m in received)
