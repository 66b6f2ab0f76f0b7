#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Host end of the HIL serial test: plays the wand's microcontroller on the
guest's /dev/ttyS1 (a 16550 UART that QEMU wires to a unix socket).

  serial_peer.py <socket> <results-dir>

Writes <results-dir>/expected.json (what the guest must decode and count,
derived here from the protocol in docs/serial.md with this script's own
checksum code), waits for <results-dir>/serial.ready (the guest's source has
the port open), then sends the stream in uneven chunks. After the stream it
stays silent until the guest reports it noticed (silent.seen), then sends
heartbeats until the guest reports it noticed those too (alive.seen).
"""
import json, os, random, socket, sys, time

sock_path, res = sys.argv[1], sys.argv[2]


def line(body, checksum=None):
    x = 0
    for c in body.encode():
        x ^= c
    return "$%s*%02X\r\n" % (body, x if checksum is None else checksum)


def wrong(body):
    x = 0
    for c in body.encode():
        x ^= c
    return line(body, x ^ 0x5A)


stream = [
    line("BTN,record,press"),
    "noise!\r\n",                       # 6 garbage bytes (line ends are not counted)
    line("HB,1"),
    line("IMU,0.7071067811865476,0,0.7071067811865476,0"),
    wrong("BTN,record,release"),        # bad checksum: dropped
    line("HB,2"),
    "$BTN,rec",                         # partial: cut by the next '$'
    line("HB,5"),                       # 3 and 4 missing: 2 heartbeats lost
    line("BTN,record,release"),
    "$BTN,mark,press\r\n",              # no checksum at all
    line("BTN,mark,maybe"),             # known type, bad field
    line("FOO,1,2"),                    # unknown type
    "$" + "X" * 120 + "\r\n",           # overlong
    "\x00\xff~",                        # 3 garbage bytes
    line("IMU,1,0,0,0"),
    line("BTN,mark,press"),
    line("BTN,mark,release"),
    line("BTN,cancel,press"),           # end marker: the guest waits for it
    line("BTN,cancel,release"),
]
expected = {
    "events": [["record", "press"], ["record", "release"], ["mark", "press"],
               ["mark", "release"], ["cancel", "press"], ["cancel", "release"]],
    "imu": [[0.7071067811865476, 0, 0.7071067811865476, 0], [1, 0, 0, 0]],
    "lines_ok": 11, "garbage_bytes": 9, "partial_lines": 1, "overlong_lines": 1,
    "bad_checksum": 2, "malformed": 1, "unknown_type": 1, "heartbeat_gaps": 2,
    "heartbeats": 3,
}
data = "".join(stream).encode("latin-1")
expected["bytes"] = len(data)
with open(os.path.join(res, "expected.json"), "w") as f:
    json.dump(expected, f)


def wait_file(name, timeout):
    end = time.time() + timeout
    while not os.path.exists(os.path.join(res, name)):
        if time.time() > end:
            sys.exit("peer: timed out waiting for %s" % name)
        time.sleep(0.02)


end = time.time() + 120
s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
while True:
    try:
        s.connect(sock_path)
        break
    except OSError:
        if time.time() > end:
            sys.exit("peer: cannot connect to %s" % sock_path)
        time.sleep(0.05)
print("peer: connected to", sock_path, flush=True)
wait_file("serial.ready", 150)
rnd = random.Random(7)
i = 0
while i < len(data):
    n = rnd.randint(1, 24)
    s.sendall(data[i:i + n])
    i += n
    time.sleep(rnd.choice([0, 0, 0.002, 0.01]))
print("peer: sent %d bytes" % len(data), flush=True)
wait_file("silent.seen", 60)
seq = 100
while not os.path.exists(os.path.join(res, "alive.seen")):
    s.sendall(line("HB,%d" % seq).encode())
    seq += 1
    time.sleep(0.1)
    if seq > 600:
        sys.exit("peer: guest never saw the heartbeats")
print("peer: done", flush=True)
