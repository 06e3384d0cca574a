"""A LEAP hand at the serial level: Dynamixel Protocol 2.0 motors behind a pseudo-terminal.

The real ``dynamixel_sdk`` opens the pty like a USB adapter. Each emulated motor has a 256-byte
control table (X series layout); goal positions are reached at once (an ideal servo) and a homing
offset shifts the reported position, as on an X-series motor. Faults can
be injected: a motor that does not answer, one that ignores writes, a corrupt CRC. Like real motors,
they answer to the id and hear only at the baud rate in their own control table (``ID``, ``Baud_Rate``:
both writable, so ``setup_motor`` can renumber a factory-fresh motor), refuse EEPROM writes while torque
is on, and do not answer a broadcast write. A motor can be unplugged (``only_plugged``), as when motors
are set up one at a time.
"""

from __future__ import annotations

import multiprocessing
import os
import select
import struct
import termios
import tty

HEADER = b"\xff\xff\xfd\x00"
PING, READ, WRITE, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x82, 0x83
STATUS = 0x55
BROADCAST = 0xFE
ACCESS_ERROR = 0x07  # status error: e.g. an EEPROM write while torque is on
EEPROM_END = 64      # X series: addresses below are EEPROM, writable only with torque off
BAUD_CODES = {9600: 0, 57600: 1, 115200: 2, 1_000_000: 3, 2_000_000: 4, 3_000_000: 5, 4_000_000: 6}  # X series
FACTORY_ID, FACTORY_BAUDRATE = 1, 57600  # an X-series motor out of the box
ADDR = {"model": 0, "firmware": 6, "id": 7, "baud": 8, "homing": 20, "torque": 64, "goal": 116, "present": 132,
        "voltage": 144, "temperature": 146, "current": 126, "velocity": 128, "current_limit": 38}


def crc16(data: bytes) -> int:
    crc = 0
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else crc << 1
            crc &= 0xFFFF
    return crc


def stuff(payload: bytes) -> bytes:
    return payload.replace(b"\xff\xff\xfd", b"\xff\xff\xfd\xfd")


def unstuff(payload: bytes) -> bytes:
    return payload.replace(b"\xff\xff\xfd\xfd", b"\xff\xff\xfd")


def packet(motor_id: int, instruction: int, params: bytes) -> bytes:
    body = stuff(bytes([instruction]) + params)
    head = HEADER + bytes([motor_id]) + struct.pack("<H", len(body) + 2)
    return head + body + struct.pack("<H", crc16(head + body))


class Motor:
    """One X-series control table, a view on memory shared with the emulator's process."""

    def __init__(self, table: memoryview, motor_id: int | None = None, model: int = 1240, baudrate: int = 4_000_000):
        """A view on ``table``; with ``motor_id``, a new motor of that id and baud rate at 2048 ticks (180 degrees)."""
        self.table = table
        if motor_id is not None:
            struct.pack_into("<H", self.table, ADDR["model"], model)
            self.table[ADDR["firmware"]] = 52
            self.table[ADDR["id"]] = motor_id
            self.table[ADDR["baud"]] = BAUD_CODES[baudrate]
            struct.pack_into("<H", self.table, ADDR["voltage"], 50)  # 5.0 V
            self.table[ADDR["temperature"]] = 31
            struct.pack_into("<i", self.table, ADDR["present"], 2048)
            struct.pack_into("<i", self.table, ADDR["goal"], 2048)

    def write(self, address: int, data: bytes) -> None:
        homing = struct.unpack_from("<i", self.table, ADDR["homing"])[0]
        self.table[address:address + len(data)] = data
        moved = struct.unpack_from("<i", self.table, ADDR["homing"])[0] - homing
        if moved:  # Present_Position = actual position + Homing_Offset
            present = struct.unpack_from("<i", self.table, ADDR["present"])[0]
            struct.pack_into("<i", self.table, ADDR["present"], present + moved)
        if address <= ADDR["goal"] < address + len(data) and self.table[ADDR["torque"]]:
            self.table[ADDR["present"]:ADDR["present"] + 4] = self.table[ADDR["goal"]:ADDR["goal"] + 4]

    def read(self, address: int, length: int) -> bytes:
        return bytes(self.table[address:address + length])

    @property
    def id(self) -> int:
        return self.table[ADDR["id"]]

    @property
    def baudrate(self) -> int | None:
        """The rate its ``Baud_Rate`` register sets (bps); None for a code the X series does not know."""
        return next((rate for rate, code in BAUD_CODES.items() if code == self.table[ADDR["baud"]]), None)


class IdSet:
    """A set of motor ids kept as 256 flags in shared memory (the motors that stop answering)."""

    def __init__(self, flags: memoryview):
        self.flags = flags

    def add(self, motor_id: int) -> None:
        self.flags[motor_id] = 1

    def clear(self) -> None:
        self.flags[:] = bytes(len(self.flags))

    def __contains__(self, motor_id: int) -> bool:
        return bool(self.flags[motor_id])


# Shared memory layout: silent, deaf and unplugged flags, the corrupt-reply counter, one control table per motor.
SILENT, DEAF, UNPLUGGED, CORRUPT, TABLES, TABLE_SIZE = 0, 256, 512, 768, 772, 256


class _Motors:
    def __init__(self, memory, ids):
        view = memoryview(memory).cast("B")
        self.view = view
        self.ids = sorted(ids)
        self.silent = IdSet(view[SILENT:DEAF])
        self.deaf = IdSet(view[DEAF:UNPLUGGED])
        self.unplugged = IdSet(view[UNPLUGGED:CORRUPT])
        self.motors = {i: Motor(view[TABLES + k * TABLE_SIZE:TABLES + (k + 1) * TABLE_SIZE])
                       for k, i in enumerate(self.ids)}

    @property
    def corrupt_replies(self) -> int:
        return struct.unpack_from("<i", self.view, CORRUPT)[0]

    @corrupt_replies.setter
    def corrupt_replies(self, n: int) -> None:
        struct.pack_into("<i", self.view, CORRUPT, n)


class DynamixelEmulator:
    """``with DynamixelEmulator([0, 1, ...]) as hand: hand.port`` is a serial port path.

    The motors answer from their own process, as hardware would: a thread would share the GIL
    with the SDK's busy-polling receive loop and miss its 34 ms packet timeout now and then.
    ``motors``, ``received``, ``silent`` and ``corrupt_replies`` are live views for the test.
    ``motors`` and the fault sets are keyed by the motor's place in ``ids``, which is its id unless
    ``factory_fresh`` (every motor then starts as it leaves the factory: id 1 at 57600 baud).
    """

    def __init__(self, ids, model: int = 1240, baudrate: int = 4_000_000, factory_fresh: bool = False):
        context = multiprocessing.get_context("spawn")
        self._memory = context.RawArray("B", TABLES + TABLE_SIZE * len(ids))
        shared = _Motors(self._memory, ids)
        for i, motor in shared.motors.items():
            Motor(motor.table, *((FACTORY_ID, model, FACTORY_BAUDRATE) if factory_fresh else (i, model, baudrate)))
        self._shared = shared
        self._control, child = context.Pipe()
        self._process = context.Process(target=_serve, args=(self._memory, shared.ids, child), daemon=True)
        self.port = ""

    def __enter__(self):
        self._process.start()
        self.port = self._control.recv()
        return self

    def __exit__(self, *exc):
        self._control.send("stop")
        self._process.join(timeout=5)
        if self._process.is_alive():
            self._process.kill()

    def _ask(self, question: str):
        self._control.send(question)
        return self._control.recv()

    @property
    def motors(self) -> dict[int, Motor]:
        self._ask("sync")  # every packet already on the wire is handled before the test looks
        return self._shared.motors

    @property
    def received(self) -> list[tuple[int, int, bytes]]:
        """(id, instruction, params) of every instruction the motors got, in order."""
        return self._ask("received")

    @property
    def silent(self) -> IdSet:
        return self._shared.silent

    def only_plugged(self, *places: int) -> None:
        """Only the motors at these places of ``ids`` are on the bus (none: every motor)."""
        self._ask("sync")
        self._shared.unplugged.clear()
        for place in self._shared.ids if places else []:
            if place not in places:
                self._shared.unplugged.add(place)

    @property
    def deaf(self) -> IdSet:
        """Motors that acknowledge writes but keep their control table (a worn EEPROM)."""
        return self._shared.deaf

    @property
    def corrupt_replies(self) -> int:
        return self._shared.corrupt_replies

    @corrupt_replies.setter
    def corrupt_replies(self, n: int) -> None:
        self._shared.corrupt_replies = n


def _serve(memory, ids, control) -> None:
    master, slave = os.openpty()
    tty.setraw(slave)
    bus = _Bus(_Motors(memory, ids), master, slave)
    control.send(os.ttyname(slave))
    while True:
        ready, _, _ = select.select([master, control], [], [])
        if master in ready:
            bus.feed()
        if control in ready:
            while select.select([master], [], [], 0)[0]:
                bus.feed()  # a packet written before the question is handled before the answer
            try:
                question = control.recv()
            except EOFError:  # the test process is gone
                break
            if question == "stop":
                break
            control.send(bus.received if question == "received" else None)
    os.close(master)
    os.close(slave)


class _Bus:
    """The motors' side of the wire: parse instruction packets, answer with status packets."""

    def __init__(self, shared: _Motors, master: int, slave: int):
        self.shared, self.master, self.slave = shared, master, slave
        self.motors = shared.motors
        self.received: list[tuple[int, int, bytes]] = []
        self.buffer = b""

    def _reply(self, place: int, motor_id: int, params: bytes = b"", error: int = 0) -> None:
        """A status packet from the motor at ``place``, under the id it was addressed by."""
        if place in self.shared.silent:
            return
        data = packet(motor_id, STATUS, bytes([error]) + params)
        if self.shared.corrupt_replies:
            self.shared.corrupt_replies -= 1
            data = data[:-1] + bytes([data[-1] ^ 0xFF])
        os.write(self.master, data)

    def feed(self) -> None:
        self.buffer += os.read(self.master, 4096)
        while True:
            start = self.buffer.find(HEADER)
            if start < 0 or len(self.buffer) < start + 7:
                break
            length = struct.unpack_from("<H", self.buffer, start + 5)[0]
            end = start + 7 + length
            if len(self.buffer) < end:
                break
            raw, self.buffer = self.buffer[start:end], self.buffer[end:]
            if crc16(raw[:-2]) != struct.unpack_from("<H", raw, len(raw) - 2)[0]:
                continue  # a real motor ignores a corrupt instruction
            body = unstuff(raw[7:-2])
            self._handle(raw[4], body[0], body[1:], termios.tcgetattr(self.slave)[5])

    def _listening(self, port_speed: int) -> dict[int, int]:
        """{id: place} of the plugged motors whose baud rate is the port's (the others hear noise)."""
        return {m.id: place for place, m in self.motors.items()
                if place not in self.shared.unplugged and getattr(termios, f"B{m.baudrate}", None) == port_speed}

    def _handle(self, motor_id: int, instruction: int, params: bytes, port_speed: int) -> None:
        self.received.append((motor_id, instruction, params))
        listening = self._listening(port_speed)
        targets = (sorted(listening.items()) if motor_id == BROADCAST
                   else [(motor_id, listening[motor_id])] if motor_id in listening else [])
        if instruction == PING:
            for i, place in targets:
                self._reply(place, i, self.motors[place].read(0, 2) + self.motors[place].read(ADDR["firmware"], 1))
        elif instruction == READ and targets:
            address, length = struct.unpack_from("<HH", params)
            i, place = targets[0]
            self._reply(place, i, self.motors[place].read(address, length))
        elif instruction == WRITE:
            address = struct.unpack_from("<H", params)[0]
            for i, place in targets:
                locked = address < EEPROM_END and self.motors[place].table[ADDR["torque"]]
                if place not in self.shared.deaf and not locked:
                    self.motors[place].write(address, params[2:])
                if motor_id != BROADCAST:  # a broadcast write gets no status packet
                    self._reply(place, i, error=ACCESS_ERROR if locked else 0)
        elif instruction == SYNC_READ:
            address, length = struct.unpack_from("<HH", params)
            for i in params[4:]:
                if i in listening:
                    self._reply(listening[i], i, self.motors[listening[i]].read(address, length))
        elif instruction == SYNC_WRITE:
            address, length = struct.unpack_from("<HH", params)
            for k in range(4, len(params), length + 1):
                place = listening.get(params[k])
                locked = address < EEPROM_END and place is not None and self.motors[place].table[ADDR["torque"]]
                if place is not None and place not in self.shared.deaf and not locked:
                    self.motors[place].write(address, params[k + 1:k + 1 + length])
