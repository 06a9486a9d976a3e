"""The simulated autopilot's MAVLink services, each a mixin of ``Autopilot``: parameters
(PARAM_REQUEST_LIST paced per step, READ, SET announced on every link), commands
(COMMAND_LONG / COMMAND_INT: arming, modes, message intervals, DO_SET_SERVO...), missions
(upload and download, seq 0 = home) and MAVFTP (answered with NAKs: no file system).

Per-link state is the link's ``LinkSession`` (``self.sessions[link]``)."""
from __future__ import annotations

import logging
import struct

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.autopilot.mission import MissionItem, UploadSession
from sitl.autopilot.params import MAX_SERVO_CHANNELS
from sitl.autopilot.telemetry import autopilot_version, build, home_position

log = logging.getLogger("sitl")

ACCEPTED, TEMP_REJECTED, DENIED, UNSUPPORTED, FAILED = 0, 1, 2, 3, 4
FORCE_ARM, FORCE_DISARM = 2989, 21196
PARAMS_PER_STEP = 20
FTP_OPEN_RO, FTP_NAK, FTP_ERR_FILE_NOT_FOUND, FTP_ERR_UNKNOWN = 4, 129, 10, 7


def param_name(param_id) -> str:
    if isinstance(param_id, bytes):
        param_id = param_id.decode(errors="replace")
    return param_id.split("\0", 1)[0]


class ParamService:
    def _param_value(self, link, name: str):
        p = self.params.get(name)
        return link.mav.param_value_encode(name.encode(), p.value, p.ptype, len(self.params), self.params.index_of(name))

    def _on_param_request_list(self, link, msg) -> None:
        if self._for_us(msg):
            self.sessions[link].param_queue = list(range(len(self.params)))

    def _pace_params(self) -> None:
        for link in self.links:
            queue = self.sessions[link].param_queue
            for _ in range(min(PARAMS_PER_STEP, len(queue))):
                link.send(self._param_value(link, self.params.by_index(queue.pop(0)).name))

    def _on_param_request_read(self, link, msg) -> None:
        if not self._for_us(msg):
            return
        if msg.param_index >= 0:
            p = self.params.by_index(msg.param_index)
        else:
            p = self.params.get(param_name(msg.param_id))
        if p is not None:
            link.send(self._param_value(link, p.name))

    def _on_param_set(self, link, msg) -> None:
        if not self._for_us(msg):
            return
        name = param_name(msg.param_id)
        if name not in self.params:
            log.warning("PARAM_SET of unknown %s", name)
            return
        if not self.params.set(name, float(msg.param_value)):
            log.warning("PARAM_SET %s=%r refused", name, msg.param_value)
        if name == "SYSID_THISMAV":
            for lk in self.links:
                lk.mav.srcSystem = self.sysid
        for lk in self.links:  # ArduPilot announces a change on every link
            lk.send(self._param_value(lk, name))


class CommandService:
    def _on_set_mode(self, link, msg) -> None:
        if not self._for_us(msg):
            return
        result = self._mode_request(msg.base_mode, msg.custom_mode)
        link.send(link.mav.command_ack_encode(mavlink.MAVLINK_MSG_ID_SET_MODE, result))

    def _mode_request(self, base_mode: float, custom_mode: float) -> int:
        if not (int(base_mode) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED):
            return FAILED
        name = self.profile.mode_name(int(custom_mode))
        if name is None:
            return FAILED
        self.set_mode(name)
        return ACCEPTED

    def _on_request_data_stream(self, link, msg) -> None:
        if self._for_us(msg):
            self.sessions[link].streams.request_data_stream(msg.req_stream_id, msg.req_message_rate,
                                                            bool(msg.start_stop))

    def _on_timesync(self, link, msg) -> None:
        if msg.tc1 == 0:
            link.send(link.mav.timesync_encode(int(self.now_s * 1e9), msg.ts1))

    def _on_command_long(self, link, msg) -> None:
        self._command(link, msg, [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7])

    def _on_command_int(self, link, msg) -> None:
        self._command(link, msg, [msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z])

    def _command(self, link, msg, prm) -> None:
        if not self._for_us(msg) or getattr(msg, "target_component", 0) not in (0, 1):
            return
        cmd = msg.command
        after = []
        if cmd == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            if prm[0] == 1:
                result = self.arm(force=int(prm[1]) == FORCE_ARM)
            elif prm[0] == 0:
                result = self.disarm()
            else:
                result = DENIED
        elif cmd == mavlink.MAV_CMD_DO_SET_MODE:
            result = self._mode_request(prm[0], prm[1])
        elif cmd == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            result = self._message_interval(link, int(prm[0]), prm[1])
        elif cmd == mavlink.MAV_CMD_GET_MESSAGE_INTERVAL:
            result = ACCEPTED
            after.append(link.mav.message_interval_encode(int(prm[0]),
                                                          self.sessions[link].streams.interval_us(int(prm[0]))))
        elif cmd == mavlink.MAV_CMD_REQUEST_MESSAGE:
            m = build(self, link.mav, int(prm[0]))
            result = ACCEPTED if m is not None else FAILED
            if m is not None:
                after.append(m)
        elif cmd == mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            result = ACCEPTED
            after.append(autopilot_version(self, link.mav))
        elif cmd == mavlink.MAV_CMD_GET_HOME_POSITION:
            result = ACCEPTED
            after.append(home_position(self, link.mav))
        elif cmd == mavlink.MAV_CMD_DO_SET_SERVO:
            n, value = int(prm[0]), int(prm[1])
            if 1 <= n <= MAX_SERVO_CHANNELS and self.params[f"SERVO{n}_FUNCTION"] == 0 and 0 <= value <= 2200:
                self.servo_set[n] = value
                result = ACCEPTED
            else:
                result = FAILED
        elif cmd == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            result = self._mode_request(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, self.profile.modes.get("RTL", -1))
        else:
            result = UNSUPPORTED
        link.send(link.mav.command_ack_encode(cmd, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))
        for m in after:
            link.send(m)

    def _message_interval(self, link, msg_id: int, interval_us: float) -> int:
        """ArduPilot's cap: an interval (whole ms) under 1.25 main-loop periods is DENIED, said
        in a STATUSTEXT, and the stream keeps its old rate."""
        loop_period_us = 1e6 / max(1.0, self.params["SCHED_LOOP_RATE"])
        if interval_us > 0 and int(interval_us / 1000.0) * 800 < loop_period_us:
            self.statustext(f"Requested rate for message ID {msg_id} too fast. Increase SCHED_LOOP_RATE")
            return DENIED
        return ACCEPTED if self.sessions[link].streams.set_message_interval(msg_id, interval_us, self.now_s) else FAILED


class MissionService:
    def _on_mission_request_list(self, link, msg) -> None:
        if not self._for_us(msg):
            return
        mtype = getattr(msg, "mission_type", 0)
        count = self.mission.count if mtype == 0 else 0
        link.send(link.mav.mission_count_encode(msg.get_srcSystem(), msg.get_srcComponent(), count, mtype))

    def _send_item(self, link, msg, seq: int) -> None:
        mtype = getattr(msg, "mission_type", 0)
        if mtype != 0 or not (0 <= seq < self.mission.count):
            link.send(link.mav.mission_ack_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                  mavlink.MAV_MISSION_INVALID_SEQUENCE, mtype))
            return
        it = self.mission.items[seq]
        link.send(link.mav.mission_item_int_encode(
            msg.get_srcSystem(), msg.get_srcComponent(), it.seq, it.frame, it.command,
            int(seq == self.mission.current_seq), it.autocontinue, it.param1, it.param2, it.param3, it.param4,
            it.x, it.y, it.z, 0))

    def _on_mission_request_int(self, link, msg) -> None:
        if self._for_us(msg):
            self._send_item(link, msg, msg.seq)

    def _on_mission_request(self, link, msg) -> None:
        if self._for_us(msg):
            self._send_item(link, msg, msg.seq)

    def _on_mission_count(self, link, msg) -> None:
        if not self._for_us(msg):
            return
        mtype = getattr(msg, "mission_type", 0)
        if mtype != 0:
            link.send(link.mav.mission_ack_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                  mavlink.MAV_MISSION_UNSUPPORTED, mtype))
            return
        if msg.count == 0:
            self.mission.clear()
            link.send(link.mav.mission_ack_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                  mavlink.MAV_MISSION_ACCEPTED, 0))
            return
        self.sessions[link].upload = UploadSession(msg.count, msg.get_srcSystem(), msg.get_srcComponent(), [],
                                                   self.now_s)
        link.send(link.mav.mission_request_int_encode(msg.get_srcSystem(), msg.get_srcComponent(), 0, 0))

    def _on_mission_item_int(self, link, msg) -> None:
        self._receive_item(link, msg, msg.x, msg.y)

    def _on_mission_item(self, link, msg) -> None:
        self._receive_item(link, msg, int(round(msg.x * 1e7)), int(round(msg.y * 1e7)))

    def _receive_item(self, link, msg, x: int, y: int) -> None:
        session = self.sessions[link]
        up = session.upload
        if up is None or not self._for_us(msg):
            return
        if msg.seq != up.next_seq:  # repeated or out of order: ask again for what we need
            link.send(link.mav.mission_request_int_encode(up.peer_sysid, up.peer_compid, up.next_seq, 0))
            return
        up.received.append(MissionItem(msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue,
                                       msg.param1, msg.param2, msg.param3, msg.param4, x, y, msg.z))
        up.last_activity_s = self.now_s
        if up.next_seq < up.count:
            link.send(link.mav.mission_request_int_encode(up.peer_sysid, up.peer_compid, up.next_seq, 0))
            return
        self.mission.replace_all(up.received)
        session.upload = None
        link.send(link.mav.mission_ack_encode(up.peer_sysid, up.peer_compid, mavlink.MAV_MISSION_ACCEPTED, 0))

    def _on_mission_clear_all(self, link, msg) -> None:
        if self._for_us(msg):
            self.mission.clear()
            link.send(link.mav.mission_ack_encode(msg.get_srcSystem(), msg.get_srcComponent(),
                                                  mavlink.MAV_MISSION_ACCEPTED, getattr(msg, "mission_type", 0)))

    def _on_mission_set_current(self, link, msg) -> None:
        if self._for_us(msg) and self.mission.set_current(msg.seq):
            link.send(link.mav.mission_current_encode(self.mission.current_seq))


class FtpService:
    def _on_file_transfer_protocol(self, link, msg) -> None:
        """MAVFTP: this SITL has no file system; every request gets a NAK, so MAVProxy and QGC
        fall back to the parameter protocol at once (open of @PARAM/param.pck included)."""
        if msg.target_system not in (0, self.sysid):
            return
        payload = bytes(msg.payload)
        seq, session, opcode = struct.unpack_from("<HBB", payload, 0)
        error = FTP_ERR_FILE_NOT_FOUND if opcode == FTP_OPEN_RO else FTP_ERR_UNKNOWN
        reply = struct.pack("<HBBBBBBI", (seq + 1) & 0xFFFF, session, FTP_NAK, 1, opcode, 0, 0, 0) + bytes([error])
        link.send(link.mav.file_transfer_protocol_encode(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                         list(reply.ljust(251, b"\0"))))
