"""Commands the SITL carries out for the stations, through the flight controller's station link
(the one port a station already has), and the winch's status back to them.

- MAV_CMD_DO_WINCH, addressed to the winch (component 169), to this flight controller or to
  every component: passed to the SITL unchanged (a router's forward: the station stays its
  source), which answers with a COMMAND_ACK from component 169; that answer and the winch's
  WINCH_STATUS are passed back as the winch's frames, the status at WINCH_STATUS_HZ of wall
  time to every station, the answer to the station that asked. They are re-framed for the
  station link (`as_winch`): numbered in the winch's own sequence there (passing on one status
  in several, the SITL's numbers would have gaps that stations count as lost frames) and
  signed when the link signs.
- MAV_CMD_INJECT_FAILURE, addressed to this flight controller: DENIED while SYS_FAILURE_EN is
  0; otherwise passed to the SITL (which simulates the failure, or answers UNSUPPORTED), and the
  SITL's result is this flight controller's COMMAND_ACK to the station that asked.
Answers come in the order the SITL received the commands, so the stations waiting for one
command are queued in order; at most MAX_WAITING per command (a SITL that never answers cannot
grow the queue: the oldest waiter is dropped, and a station resends).
"""

from __future__ import annotations

import time

from mavlink_io.endpoint import MavlinkEndpoint, mavlink, pack_in_sequence
from mavlink_io.identity import FC_COMPONENT_ID, SITL_COMPONENT_ID

WINCH_COMPONENT_ID = mavlink.MAV_COMP_ID_WINCH
WINCH_STATUS_HZ = 5.0
RELAYED = (mavlink.MAV_CMD_DO_WINCH, mavlink.MAV_CMD_INJECT_FAILURE)
MAX_WAITING = 16


class SitlCommands:
    def __init__(self, hil: MavlinkEndpoint):
        self.hil = hil
        self.waiting: dict[int, list] = {}  # command -> stations waiting for its answer
        self.winch_status = None  # the latest WINCH_STATUS from the SITL
        self._next_status = 0.0
        self._winch = mavlink.MAVLink(None, srcComponent=WINCH_COMPONENT_ID)

    @staticmethod
    def addressed(msg, system_id: int) -> bool:
        """Whether a COMMAND_LONG / COMMAND_INT is one of ours to pass on."""
        if msg.command not in RELAYED or msg.target_system not in (0, system_id):
            return False
        components = (0, FC_COMPONENT_ID, WINCH_COMPONENT_ID) \
            if msg.command == mavlink.MAV_CMD_DO_WINCH else (0, FC_COMPONENT_ID)
        return msg.target_component in components

    def forward(self, msg, station) -> None:
        """Passes a station's command to the SITL; its answer will go to `station`."""
        queue = self.waiting.setdefault(msg.command, [])
        queue.append(station)
        del queue[:-MAX_WAITING]
        if msg.command == mavlink.MAV_CMD_DO_WINCH:
            self.hil.send_bytes(bytes(msg.get_msgbuf()), self.hil.remote)
            return
        self.hil.send(self.hil.mav.command_long_encode(
            msg.target_system, SITL_COMPONENT_ID, msg.command, 0, msg.param1, msg.param2,
            msg.param3, msg.param4, msg.param5, msg.param6, msg.param7))

    def on_ack(self, msg):
        """(the station that asked or None, the answer to send it: the winch's COMMAND_ACK
        message itself, or a MAV_RESULT for ours) for a COMMAND_ACK from the SITL."""
        queue = self.waiting.get(msg.command)
        station = queue.pop(0) if queue else None
        if msg.command == mavlink.MAV_CMD_DO_WINCH:
            return station, msg
        return station, int(msg.result)

    def on_status(self, msg) -> None:
        self.winch_status = msg

    def as_winch(self, msg, station_mav) -> bytes:
        """A winch message from the SITL as a frame of the winch on the station link whose
        MAVLink state is station_mav: the winch's next number there, the link's signing."""
        self._winch.srcSystem = msg.get_srcSystem()
        self._winch.signing = station_mav.signing
        return pack_in_sequence(self._winch, msg)

    def status_due(self):
        """The winch's latest WINCH_STATUS message, if it is time to pass it on."""
        now = time.monotonic()
        if self.winch_status is None or now < self._next_status:
            return None
        self._next_status = now + 1.0 / WINCH_STATUS_HZ
        return self.winch_status
