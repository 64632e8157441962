#!/usr/bin/python3
"""ARIA's wander example, rewritten on plain sockets: an ARCOS client for `tracklab serve`.

ARIA is not packaged in Debian, so this is not ARIA: it is a fresh program that behaves as
ARIA's examples/wander.cpp does, with its four actions resolved by priority each SIP cycle:

  ArActionStallRecover   (100)  a wheel stalled: back up 0.5 s, then turn away 1 s
  ArActionBumpers        (75)   a bumper pressed: back off and turn away from the pressed side
  ArActionAvoidFront     (50)   an obstacle within 450 mm ahead (sonar): slow to 200 mm/s and
                                turn 15 deg per cycle toward the freer side until clear
  ArActionConstantVelocity(25)  otherwise 400 mm/s straight on

It speaks the protocol of shared/docs/arcos-protocol.md: SYNC0-2, OPEN, ENABLE 1, then VEL and
RVEL every motor report (SIP, 100 ms), reading the SIP's stall, bumper and sonar fields.

  /usr/bin/python3 examples/arcos-wander/wander.py [--port 8101] [--seconds 60]
"""
import argparse
import socket
import struct
import sys
import time


def checksum(body):
    c = 0
    i = 0
    while i + 1 < len(body):
        c = (c + ((body[i] << 8) | body[i + 1])) & 0xFFFF
        i += 2
    if i < len(body):
        c ^= body[i]
    return c


def packet(cmd, arg=None):
    body = bytes([cmd])
    if arg is not None:
        body += bytes([0x3B if arg >= 0 else 0x1B]) + struct.pack("<H", abs(int(arg)))
    c = checksum(body)
    return bytes([0xFA, 0xFB, len(body) + 2]) + body + bytes([c >> 8, c & 0xFF])


class Link:
    def __init__(self, host, port):
        self.s = socket.create_connection((host, port), timeout=5)
        self.buf = b""

    def send(self, cmd, arg=None):
        self.s.sendall(packet(cmd, arg))

    def next(self):
        """The next valid packet as (type, data)."""
        while True:
            i = self.buf.find(b"\xfa\xfb")
            if i >= 0 and len(self.buf) >= i + 3:
                n = self.buf[i + 2]
                if len(self.buf) >= i + 3 + n:
                    body = self.buf[i + 3:i + 1 + n]
                    want = (self.buf[i + 1 + n] << 8) | self.buf[i + 2 + n]
                    self.buf = self.buf[i + 3 + n:]
                    if checksum(body) == want:
                        return body[0], body[1:]
                    continue
            chunk = self.s.recv(4096)
            if not chunk:
                raise ConnectionError("serve closed the connection")
            self.buf += chunk


def decode_sip(d):
    x, y, th, lv, rv = struct.unpack_from("<HHhhh", d, 0)
    stall_bumpers, = struct.unpack_from("<H", d, 11)
    flags, = struct.unpack_from("<H", d, 15)
    n = d[18]
    sonar = {}
    for k in range(n):
        num, rng = struct.unpack_from("<BH", d, 19 + 3 * k)
        sonar[num] = rng
    return dict(x=x, y=y, th=th * 360.0 / 4096, left=lv, right=rv, stall_left=stall_bumpers & 1,
                stall_right=(stall_bumpers >> 8) & 1, rear=(stall_bumpers >> 1) & 0x7F,
                front=(stall_bumpers >> 9) & 0x7F, flags=flags, sonar=sonar)


class Wander:
    """The four actions; step() returns (vel mm/s, rvel deg/s) for one 100 ms cycle."""

    def __init__(self):
        self.ranges = {i: 5000 for i in range(16)}
        self.recover = 0      # cycles of stall recovery left
        self.bump = 0         # cycles of bumper escape left
        self.escape_turn = 0  # deg/s while escaping
        self.avoid_dir = 0    # +1 left, -1 right while avoiding; 0 when clear
        self.counts = {"stall": 0, "bumpers": 0, "avoid": 0, "constant": 0}

    def step(self, sip):
        self.ranges.update(sip["sonar"])
        r = self.ranges
        # ArActionStallRecover
        if (sip["stall_left"] or sip["stall_right"]) and self.recover == 0:
            self.recover = 15
        if self.recover:
            self.recover -= 1
            self.counts["stall"] += 1
            return (-200, 0) if self.recover > 10 else (0, 45)
        # ArActionBumpers: front segments 0..4 left to right, rear likewise
        if sip["front"] and self.bump == 0:
            left_hit = sip["front"] & 0b00011
            self.bump, self.escape_turn, self.escape_v = 12, (-40 if left_hit else 40), -150
        elif sip["rear"] and self.bump == 0:
            self.bump, self.escape_turn, self.escape_v = 8, 40, 150
        if self.bump:
            self.bump -= 1
            self.counts["bumpers"] += 1
            return (self.escape_v, 0) if self.bump > 6 else (0, self.escape_turn)
        # ArActionAvoidFront: the front discs 2..5 (+-30 deg) within 450 mm of the bumper ring
        front = min(r[2], r[3], r[4], r[5])
        if front < 450 + 210:
            if self.avoid_dir == 0:
                left = min(r[0], r[1], r[2])
                right = min(r[5], r[6], r[7])
                self.avoid_dir = 1 if left > right else -1
            self.counts["avoid"] += 1
            return (200 if front > 350 else 0, 45 * self.avoid_dir)
        self.avoid_dir = 0
        # ArActionConstantVelocity
        self.counts["constant"] += 1
        return (400, 0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=8101)
    ap.add_argument("--seconds", type=float, default=60, help="robot time to wander (SIP cycles)")
    a = ap.parse_args()
    link = Link(a.host, a.port)
    for s in range(3):  # SYNC0, SYNC1, SYNC2: each answered with the same ID
        link.send(s)
        while link.next()[0] != s:
            pass
    link.send(1)  # OPEN
    link.send(4, 1)  # ENABLE 1
    link.send(28, 1)  # SONAR 1
    w = Wander()
    cycles = 0
    start = time.time()
    try:
        while cycles < a.seconds * 10:
            t, d = link.next()
            if t not in (0x32, 0x33):
                continue
            sip = decode_sip(d)
            v, rv = w.step(sip)
            link.send(11, int(v))    # VEL
            link.send(21, int(rv))   # RVEL
            cycles += 1
    finally:
        link.send(11, 0)
        link.send(21, 0)
        link.send(4, 0)  # ENABLE 0
        link.send(2)     # CLOSE
    print("wandered %.1f s of robot time in %.1f s; cycles per action: %s; last pose "
          "x=%d y=%d mm th=%.0f deg" % (cycles / 10, time.time() - start, w.counts, sip["x"],
                                         sip["y"], sip["th"]), file=sys.stderr)


if __name__ == "__main__":
    main()
