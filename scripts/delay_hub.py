#!/usr/bin/env python3
"""
A user-space Ethernet hub with a fixed delay, for kernels without tc netem.

    scripts/delay_hub.py --delay-ms 20 TAP=NAMESPACE TAP=NAMESPACE [...]

Opens one TAP device per TAP=NAMESPACE (root only), moves each into its
namespace (the open descriptor stays attached to the device there), then
forwards every Ethernet frame read from one TAP to all the others, delay_ms
after it was read (0: at once). A hub, not a switch: DDS discovery is
multicast, so every frame must reach every host. Each frame is delayed once,
so delay_ms is the one-way delay between any two hosts, as netem delay_ms on
every host's egress gives (a request and its answer are delayed delay_ms
each). The delay is fixed, so frames leave in the order they came in; the
wait is rounded up to the millisecond by epoll. A frame for a TAP whose link
is down is dropped, as by a hub port with nothing plugged in.

Once every TAP is in its namespace it prints `delay_hub: forwarding ...` on
stdout; SIGINT or SIGTERM ends it with status 0 (closing the descriptors
deletes the TAPs). Bad input: a one-line error naming the option and value,
exit status 2. Used by scripts/bench_lab.sh; stdlib only.
"""

import argparse
import collections
import fcntl
import math
import os
import selectors
import signal
import struct
import subprocess
import sys
import time
from typing import NoReturn

TUN_DEVICE = '/dev/net/tun'
NAMESPACES = '/run/netns'  # where `ip netns add` names its namespaces
TUNSETIFF = 0x400454CA  # _IOW('T', 202, int), linux/if_tun.h
IFF_TAP = 0x0002
IFF_NO_PI = 0x1000  # frames without the 4-byte packet-information header
IFNAMSIZ = 16  # an interface name is at most 15 bytes and a NUL
FRAME_BUFFER = 65536  # more than any frame at any MTU a TAP accepts
READS_PER_WAKEUP = 64  # frames taken from one TAP before the others get a turn


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, exit status 2."""

    def error(self, message: str) -> NoReturn:
        """Print message as one line and exit 2."""
        print(f'{self.prog}: error: {message}', file=sys.stderr)
        sys.exit(2)


class HubStopped(Exception):
    """Raised by the SIGINT/SIGTERM handler to leave the forwarding loop."""


def delay_ms(text: str) -> float:
    """Return an argparse --delay-ms value: a finite number of milliseconds >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number')
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f'{text!r} is not a finite number >= 0')
    return value


def port(text: str) -> tuple[str, str]:
    """Return an argparse TAP=NAMESPACE value as (tap name, namespace)."""
    tap, sep, namespace = text.partition('=')
    if not sep or not tap or not namespace:
        raise argparse.ArgumentTypeError(f'{text!r} is not TAP=NAMESPACE')
    if (len(tap.encode()) >= IFNAMSIZ or tap in ('.', '..')
            or any(c in tap for c in '/:=') or any(c.isspace() for c in tap)):
        raise argparse.ArgumentTypeError(
            f'{text!r}: {tap!r} is not an interface name (1-{IFNAMSIZ - 1} bytes, '
            'no /, :, = or spaces)')
    return tap, namespace


def parse_arguments(argv: list[str]) -> argparse.Namespace:
    """Return the options of argv; a bad one exits 2 with a one-line error."""
    parser = OneLineParser(prog='delay_hub.py', description=__doc__.splitlines()[1])
    parser.add_argument('--delay-ms', type=delay_ms, default=0.0,
                        help='delay of every frame, in ms (default 0: at once)')
    parser.add_argument('ports', nargs='+', type=port, metavar='TAP=NAMESPACE',
                        help='a TAP device to make and the namespace to move it to')
    options = parser.parse_args(argv)
    if len(options.ports) < 2:
        parser.error(f'argument TAP=NAMESPACE: a hub needs at least 2, got '
                     f'{"=".join(options.ports[0])!r} alone')
    taps = [tap for tap, _ in options.ports]
    for tap in taps:
        if taps.count(tap) > 1:
            parser.error(f'argument TAP=NAMESPACE: TAP {tap!r} is given twice')
    return options


def open_tap(name: str) -> int:
    """Return a non-blocking descriptor of a new TAP device called name (frames, no PI)."""
    fd = os.open(TUN_DEVICE, os.O_RDWR | os.O_NONBLOCK | os.O_CLOEXEC)
    try:
        fcntl.ioctl(fd, TUNSETIFF, struct.pack('16sH22x', name.encode(), IFF_TAP | IFF_NO_PI))
    except OSError:
        os.close(fd)
        raise
    return fd


def move_to_namespace(tap: str, namespace: str) -> None:
    """Move the interface tap into the network namespace; raise OSError with ip's message."""
    if not os.path.exists(os.path.join(NAMESPACES, namespace)):
        raise OSError(f'no such namespace in {NAMESPACES} (ip netns add it first)')
    done = subprocess.run(['ip', 'link', 'set', tap, 'netns', namespace],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise OSError(done.stderr.strip() or f'ip exited {done.returncode}')


def send(fd: int, frame: bytes) -> None:
    """Write one frame to a TAP; drop it if the TAP cannot take it (link down, queue full)."""
    try:
        os.write(fd, frame)
    except OSError:
        pass


def forward(fds: list[int], delay_s: float) -> None:
    """Forward frames between the TAPs fds, each delay_s after it was read, until stopped."""
    selector = selectors.DefaultSelector()
    for fd in fds:
        selector.register(fd, selectors.EVENT_READ)
    in_flight: collections.deque[tuple[float, int, bytes]] = collections.deque()
    while True:
        timeout = None
        if in_flight:
            timeout = max(0.0, in_flight[0][0] - time.monotonic())
        for key, _ in selector.select(timeout):
            source = key.fd
            for _ in range(READS_PER_WAKEUP):
                try:
                    frame = os.read(source, FRAME_BUFFER)
                except BlockingIOError:
                    break
                if delay_s == 0:
                    broadcast(fds, source, frame)
                else:
                    in_flight.append((time.monotonic() + delay_s, source, frame))
        now = time.monotonic()
        while in_flight and in_flight[0][0] <= now:
            _, source, frame = in_flight.popleft()
            broadcast(fds, source, frame)


def broadcast(fds: list[int], source: int, frame: bytes) -> None:
    """Send a frame read from TAP source to every other TAP, as a hub does."""
    for fd in fds:
        if fd != source:
            send(fd, frame)


def stop(signum: int, frame: object) -> NoReturn:
    """Signal handler: leave the forwarding loop."""
    raise HubStopped()


def main(argv: list[str] | None = None) -> int:
    """Run the hub; return the exit status."""
    options = parse_arguments(sys.argv[1:] if argv is None else argv)
    fds: list[int] = []
    try:
        signal.signal(signal.SIGINT, stop)
        signal.signal(signal.SIGTERM, stop)
        for tap, _ in options.ports:
            try:
                fds.append(open_tap(tap))
            except OSError as error:
                print(f'delay_hub.py: error: argument TAP=NAMESPACE: cannot make TAP {tap!r} '
                      f'with {TUN_DEVICE}: {error.strerror or error}', file=sys.stderr)
                return 2
        for tap, namespace in options.ports:
            try:
                move_to_namespace(tap, namespace)
            except OSError as error:
                print(f'delay_hub.py: error: argument TAP=NAMESPACE: cannot move {tap!r} to '
                      f'namespace {namespace!r}: {error}', file=sys.stderr)
                return 2
        print(f'delay_hub: forwarding between {len(fds)} TAPs, '
              f'{options.delay_ms:g} ms one way', flush=True)
        forward(fds, options.delay_ms / 1000)
    except HubStopped:
        pass
    finally:
        for fd in fds:
            os.close(fd)
    return 0


if __name__ == '__main__':
    sys.exit(main())
