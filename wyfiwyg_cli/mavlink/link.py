"""A MAVLink 2 link to one vehicle: connection strings as pymavlink takes them, the vehicle's
heartbeat, bounded receives, and the GCS heartbeat we owe the vehicle."""

from __future__ import annotations

import collections
import contextlib
import math
import os
import struct
import sys
from dataclasses import dataclass, field

from wyfiwyg_cli.base import clock
from wyfiwyg_cli.base.errors import InputError, LinkError

GCS_HEARTBEAT_PERIOD = 1.0
_FIRMWARES = {3: "ardupilot", 12: "px4"}  # MAV_AUTOPILOT
_NOT_A_VEHICLE = (6, 18, 26, 27)  # MAV_TYPE GCS, ONBOARD_CONTROLLER, GIMBAL, ADSB: not the autopilot
_TCP_RECONNECT_DELAY = 0.25  # s between pymavlink's attempts to open a tcp: link
_PREFIXES = ("udpin:", "udpout:", "udp:", "udpbcast:", "tcp:", "tcpin:")
_SERIAL_PREFIXES = ("/dev/", "COM", "serial:")
DEFAULT_BAUD = 57600  # SiK telemetry radios' default
TEXTS_KEPT = 16  # the vehicle's last STATUSTEXTs, to say why it refused something
ACKS_KEPT = 32
# PX4 answers a DO_SET_MODE twice (mavlink_receiver.cpp acknowledges it ACCEPTED as it passes it on, then
# commander gives its verdict: on its SITL 4-12 ms later, a refusal as TEMPORARILY_REJECTED): the last
# answer counts, once both came, or this long after the first.
ANSWERED_TWICE = {("px4", 176)}
SECOND_ACK_S = 0.5


def mavutil():
    """pymavlink's mavutil with the MAVLink 2 dialect: without MAVLINK20 set before the first import,
    the 1.0 dialect is loaded and extension fields such as mission_type are silently lost."""
    os.environ["MAVLINK20"] = "1"
    from pymavlink import mavutil as mu

    return mu


def serial_address(url: str) -> tuple[str, int | None] | None:
    """(device, baud or None) of a serial connection string: DEVICE, DEVICE:BAUD or DEVICE,BAUD (as
    MAVProxy's --master takes it), optionally behind serial:; None for a network address."""
    text = url.strip()
    if not text.startswith(_SERIAL_PREFIXES):
        return None
    device, sep, baud = text.removeprefix("serial:").replace(",", ":").partition(":")
    if not device or device == "/dev/" or (sep and not (baud.isdigit() and int(baud) > 0)):
        raise InputError(f"--connect: expected a serial device as DEVICE, DEVICE:BAUD or DEVICE,BAUD "
                         f"(/dev/ttyUSB0:57600, COM3), found {url!r}")
    return device, int(baud) if sep else None


def check_url(url: str, baud: int | None = None) -> str:
    """Reject strings pymavlink would misread as a log file to replay or guess at as a device, without
    opening anything (a dry run checks them too)."""
    text = url.strip()
    if baud is not None and baud <= 0:
        raise InputError(f"--baud: expected a positive baud rate, found {baud}")
    serial = serial_address(text)
    if serial is not None:
        if baud is not None and serial[1] is not None and baud != serial[1]:
            raise InputError(f"--connect {url} and --baud {baud}: two baud rates, give one")
        return text
    if text.startswith(_PREFIXES):
        scheme, rest = text.split(":", 1)
        host, _, port = rest.rpartition(":")
        if not (host and port.isdigit() and 0 < int(port) < 65536):
            raise InputError(f"--connect: expected HOST:PORT (port 1 to 65535) after {scheme}:, found {url!r}")
        return text
    raise InputError(
        f"--connect: expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT or a serial "
        f"device (/dev/ttyUSB0, /dev/ttyUSB0:57600, COM3), found {url!r}"
    )


@dataclass
class Link:
    """One vehicle over one pymavlink connection. Every wait is bounded."""

    conn: object
    target_system: int = 1
    target_component: int = 1
    firmware: str = "ardupilot"
    vehicle_type: int = 2
    last_heartbeat: float = 0.0
    heartbeat: object = None
    latest: dict = field(default_factory=dict)  # message type -> last message from the vehicle
    # message type -> what is called with each one as it arrives, whoever is receiving (the vehicle's
    # requests that must be answered all through a flight: mavlink/terrain.py)
    handlers: dict = field(default_factory=dict)
    received: dict = field(default_factory=dict)  # message type -> clock.monotonic() when `latest` came
    param_types: dict = field(default_factory=dict)  # parameter name -> MAV_PARAM_TYPE, as the vehicle said
    _last_gcs_heartbeat: float = 0.0
    _tlog: object = None  # binary file the traffic is recorded to (pymavlink records UDP links not at all)
    url: str = ""  # what connect() opened, for reopen()
    baud: int | None = None
    # (clock.monotonic(), severity, text, id) of the vehicle's last STATUSTEXTs, chunks joined
    texts: collections.deque = field(default_factory=lambda: collections.deque(maxlen=TEXTS_KEPT))
    acks: collections.deque = field(default_factory=lambda: collections.deque(maxlen=ACKS_KEPT))  # (t, cmd, result)

    @property
    def mav(self):
        return self.conn.mav

    @property
    def armed(self) -> bool:
        return bool(self.heartbeat is not None and self.heartbeat.base_mode & 128)

    def close(self) -> None:
        self.conn.close()

    def reopen(self, timeout: float) -> None:
        """Open the same URL again and wait for the vehicle's heartbeat (after it rebooted: a TCP link
        closes with it). What was known of the vehicle is forgotten; the .tlog goes on."""
        self.conn.close()
        fresh = connect(self.url, self.baud, timeout)
        self.conn, self.heartbeat, self.last_heartbeat = fresh.conn, fresh.heartbeat, fresh.last_heartbeat
        self.latest, self.received = dict(fresh.latest), dict(fresh.received)
        if self._tlog is not None:
            self.record(self._tlog)

    def record(self, fh) -> None:
        """Write every message received and sent to `fh` as a .tlog (what ground stations record: each
        message behind its 8-byte big-endian microsecond UNIX time, pymavlink's own format)."""

        self._tlog = fh
        self.mav.set_send_callback(lambda msg, *args, **kwargs: self._log(msg))

    def _log(self, msg) -> None:
        if self._tlog is not None:
            self._tlog.write(struct.pack(">Q", int(clock.time() * 1e6) & ~3) + msg.get_msgbuf())

    def send_gcs_heartbeat(self, force: bool = False) -> None:
        now = clock.monotonic()
        if force or now - self._last_gcs_heartbeat >= GCS_HEARTBEAT_PERIOD:
            self.mav.heartbeat_send(6, 8, 0, 0, 4)  # MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, MAV_STATE_ACTIVE
            self._last_gcs_heartbeat = now

    def _from_vehicle(self, msg) -> bool:
        return msg.get_srcSystem() == self.target_system

    def _note(self, msg) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.type in _NOT_A_VEHICLE or msg.autopilot == 8:
                return
            self.heartbeat = msg
            self.last_heartbeat = clock.monotonic()
        elif kind == "STATUSTEXT":
            self._note_text(msg)
        elif kind == "COMMAND_ACK":
            self.acks.append((clock.monotonic(), msg.command, int(msg.result)))
        self.latest[kind] = msg
        self.received[kind] = clock.monotonic()

    def _note_text(self, msg) -> None:
        # A text longer than the field comes in chunks of one id (MAVLink 2; PX4 splits at 50 characters).
        text, text_id, at = msg.text.rstrip("\0"), getattr(msg, "id", 0), clock.monotonic()
        if text_id and self.texts and self.texts[-1][3] == text_id:
            at, _, before, _ = self.texts.pop()
            text = before + text
        self.texts.append((at, msg.severity, text, text_id))

    def texts_since(self, since: float, severity: int = 4) -> list[str]:
        """The vehicle's distinct STATUSTEXTs since `since` (monotonic) of `severity` or worse
        (MAV_SEVERITY_WARNING by default), oldest first."""
        said = [text.strip() for t, sev, text, _ in self.texts if t >= since and sev <= severity]
        return list(dict.fromkeys(said))

    def poll(self):
        """One message from the vehicle if one is waiting, else None (never blocks)."""
        while True:
            msg = self.conn.recv_msg()
            if msg is None:
                return None
            if msg.get_type() == "BAD_DATA":
                continue
            self._log(msg)
            if not self._from_vehicle(msg):
                continue
            self._note(msg)
            handler = self.handlers.get(msg.get_type())
            if handler is not None:
                handler(msg)
            return msg

    def recv(self, types, timeout: float, condition=None):
        """The next message of one of `types` from the vehicle (matching `condition`) within `timeout`
        seconds, or None. Messages of other types are noted (heartbeat, positions) and skipped."""
        types = {types} if isinstance(types, str) else set(types)
        deadline = clock.monotonic() + max(0.0, timeout)
        while True:
            msg = self.poll()
            if msg is not None:
                if msg.get_type() in types and (condition is None or condition(msg)):
                    return msg
                continue
            remaining = deadline - clock.monotonic()
            if remaining <= 0:
                return None
            self.wait_readable(remaining)

    def wait_readable(self, timeout: float) -> None:
        fd = getattr(self.conn, "fd", None)
        if fd is None:
            clock.sleep(min(timeout, 0.01))
            return
        clock.wait_readable(fd, timeout)

    def drain(self) -> None:
        while self.poll() is not None:
            pass

    def answer(self, command: int, since: float, final: bool = False) -> int | None:
        """The MAV_RESULT the vehicle answered `command` with since `since` (monotonic), None while it
        has not (or, for a command it answers twice, ANSWERED_TWICE, while its verdict may still come,
        unless `final`)."""
        got = [(t, result) for t, cmd, result in self.acks if cmd == command and t >= since]
        if not got:
            return None
        twice = (self.firmware, command) in ANSWERED_TWICE
        if not twice or len(got) >= 2 or final or clock.monotonic() - got[0][0] >= SECOND_ACK_S:
            return got[-1][1]
        return None

    def command(self, command: int, params=(0, 0, 0, 0, 0, 0, 0), timeout: float = 1.0, retries: int = 3,
                what: str = "") -> int:
        """COMMAND_LONG with retransmission (confirmation counts up) until COMMAND_ACK; returns the
        MAV_RESULT (`answer`). Raises LinkError if the vehicle never answers. What came before the
        command is read first: an ACK carries no sequence number, so only having come first tells an
        earlier command's (PX4's second answer to a DO_SET_MODE) from this one's."""
        p = list(params) + [0.0] * (7 - len(params))
        self.drain()
        for attempt in range(retries + 1):
            sent_at = clock.monotonic()
            self.mav.command_long_send(self.target_system, self.target_component, command, attempt, *p)
            deadline = sent_at + timeout
            while (result := self.answer(command, sent_at)) is None and (left := deadline - clock.monotonic()) > 0:
                self.recv("COMMAND_ACK", left, condition=lambda m: m.command == command)
            result = self.answer(command, sent_at, final=True) if result is None else result
            if result is not None:
                return result
        raise LinkError(f"no answer to {what or command_name(command)} after {retries + 1} attempts")

    def require(self, command: int, params=(), timeout: float = 1.0, retries: int = 3, what: str = "") -> None:
        result = self.command(command, params, timeout=timeout, retries=retries, what=what)
        if result != 0:
            raise LinkError(f"the vehicle refused {what or command_name(command)}: {result_words(result)}")


def command_name(command: int) -> str:
    entry = mavutil().mavlink.enums["MAV_CMD"].get(command)
    return entry.name if entry is not None else f"command {command}"


def result_words(result: int) -> str:
    entry = mavutil().mavlink.enums["MAV_RESULT"].get(result)
    if entry is None:
        return f"result {result}"
    return f"{entry.name} ({entry.description.rstrip('.').lower()})"


def connect(url: str, baud: int | None = None, timeout: float = 10.0, source_system: int = 255,
            source_component: int = 190) -> Link:
    """Open `url` and wait (bounded) for an autopilot's heartbeat; the link then talks to it. A serial
    device's baud rate comes from the string, else `baud`, else DEFAULT_BAUD."""
    mu = mavutil()
    url = check_url(url, baud)
    serial = serial_address(url)
    # pymavlink's tcp: retries print to stdout, which belongs to --json; and they should end with our timeout.
    retries = max(1, math.ceil(timeout / _TCP_RECONNECT_DELAY))
    try:
        with contextlib.redirect_stdout(sys.stderr):
            if serial is not None:
                conn = _open_serial(mu, serial[0], serial[1] or baud or DEFAULT_BAUD, source_system,
                                    source_component)
            else:
                conn = mu.mavlink_connection(url, source_system=source_system, source_component=source_component,
                                             autoreconnect=False, retries=retries,
                                             reconnect_delay=_TCP_RECONNECT_DELAY)
    except LinkError:
        raise
    except Exception as exc:  # noqa: BLE001 - pymavlink raises bare OSError/SerialException/...
        raise LinkError(f"{url}: cannot open the connection: {exc}") from exc
    link = Link(conn, url=url, baud=baud)
    deadline = clock.monotonic() + timeout
    try:
        while clock.monotonic() < deadline:
            link.send_gcs_heartbeat()
            msg = conn.recv_msg()
            if msg is None:
                link.wait_readable(min(0.1, max(0.0, deadline - clock.monotonic())))
                continue
            if msg.get_type() == "HEARTBEAT" and msg.type not in _NOT_A_VEHICLE and msg.autopilot != 8:
                link.target_system = msg.get_srcSystem()
                link.target_component = msg.get_srcComponent()
                link.firmware = _FIRMWARES.get(msg.autopilot, "unknown")
                link.vehicle_type = msg.type
                link._note(msg)
                return link
    except Exception:
        conn.close()
        raise
    conn.close()
    raise LinkError(f"{url}: no vehicle heartbeat within {timeout:g} s (is the vehicle on that address?)")


def _open_serial(mu, device: str, baud: int, source_system: int, source_component: int):
    """pymavlink's serial link, opened as one: mavlink_connection would replay a regular file as a log
    and take DEVICE:BAUD for a UDP address."""
    import stat

    if not device.startswith("COM"):
        try:
            mode = os.stat(device).st_mode
        except OSError as exc:
            raise LinkError(f"{device}: cannot open the serial device: {exc.strerror or exc} "
                            "(is the telemetry radio plugged in?)") from None
        if not stat.S_ISCHR(mode):
            raise LinkError(f"{device}: not a serial device (a character device such as /dev/ttyUSB0)")
    return mu.mavserial(device, baud=baud, source_system=source_system, source_component=source_component,
                        autoreconnect=False)
