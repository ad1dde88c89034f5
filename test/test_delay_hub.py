"""
scripts/delay_hub.py, the user-space delay of bench_lab.sh where the kernel has no netem.

Three hosts (network namespaces) on the hub: a UDP echo's round trip takes two
delays, a broadcast reaches both other hosts, SIGTERM ends it with status 0 and
takes the TAPs with it; bad input is a one-line error.
"""

import os
import subprocess
import sys
import time

import pytest

from harness import ROOT, wait_for

HUB = str(ROOT / 'scripts' / 'delay_hub.py')
SUBNET = '10.213.79'
HOSTS = ('a', 'b', 'c')
# In a host: answer every UDP datagram on port 7777 with itself.
ECHO_SERVER = """
import socket
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(('0.0.0.0', 7777))
print('listening', flush=True)
while True:
    data, sender = s.recvfrom(65536)
    s.sendto(data, sender)
"""
# In a host: print the best round trip (ms) of 5 echoes from argv[1], then broadcast once.
ECHO_CLIENT = """
import socket, sys, time
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.settimeout(5)
s.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
best = None
for _ in range(5):
    start = time.monotonic()
    s.sendto(b'ping', (sys.argv[1], 7777))
    assert s.recvfrom(65536)[0] == b'ping'
    trip = 1000 * (time.monotonic() - start)
    best = trip if best is None else min(best, trip)
print(f'{best:.2f}')
s.sendto(b'hello', (sys.argv[2], 7778))
"""
# In a host: print the first UDP datagram broadcast to port 7778.
BROADCAST_LISTENER = """
import socket
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind(('0.0.0.0', 7778))
print('listening', flush=True)
print(s.recvfrom(65536)[0].decode(), flush=True)
"""


def sh(*args):
    subprocess.run(args, check=True, capture_output=True)


@pytest.fixture
def namespaces():
    if os.geteuid() != 0 or not os.path.exists('/dev/net/tun'):
        pytest.skip('the hub needs root and /dev/net/tun')
    tag = f'sbh{os.getpid() % 10000}'
    names = {h: f'{tag}{h}' for h in HOSTS}
    try:
        for ns in names.values():
            sh('ip', 'netns', 'add', ns)
    except subprocess.CalledProcessError as error:
        for ns in names.values():
            subprocess.run(['ip', 'netns', 'del', ns], capture_output=True)
        pytest.skip(f'cannot make network namespaces here: {error.stderr.decode().strip()}')
    yield names
    for ns in names.values():
        subprocess.run(['ip', 'netns', 'del', ns], capture_output=True)


def start_hub(names, delay_ms, log):
    """Start the hub over one TAP per namespace and give each host an address."""
    hub = subprocess.Popen(
        [sys.executable, HUB, '--delay-ms', str(delay_ms),
         *(f'{ns}e={ns}' for ns in names.values())],
        stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    wait_for(lambda: 'forwarding' in log_of(log) or hub.poll() is not None, 10, 'the hub')
    assert hub.poll() is None, log_of(log)
    for i, ns in enumerate(names.values(), start=1):
        sh('ip', '-n', ns, 'addr', 'add', f'{SUBNET}.{i}/24', 'dev', f'{ns}e')
        sh('ip', '-n', ns, 'link', 'set', f'{ns}e', 'up')
    return hub


def log_of(log):
    log.flush()
    with open(log.name) as handle:
        return handle.read()


def in_host(ns, script, *args):
    return ['ip', 'netns', 'exec', ns, sys.executable, '-c', script, *args]


def round_trip_ms(names, tmp_path):
    """Return the best echo round trip a -> b in ms; check that c heard a's broadcast."""
    with open(tmp_path / 'server.log', 'w+') as server_log, \
            open(tmp_path / 'listener.log', 'w+') as listener_log:
        server = subprocess.Popen(in_host(names['b'], ECHO_SERVER), stdout=server_log)
        listener = subprocess.Popen(in_host(names['c'], BROADCAST_LISTENER), stdout=listener_log)
        try:
            wait_for(lambda: 'listening' in log_of(server_log)
                     and 'listening' in log_of(listener_log), 10, 'the echo server')
            client = subprocess.run(in_host(names['a'], ECHO_CLIENT, f'{SUBNET}.2',
                                            f'{SUBNET}.255'),
                                    capture_output=True, text=True, timeout=60)
            assert client.returncode == 0, client.stderr
            listener.wait(timeout=10)
            assert log_of(listener_log).split() == ['listening', 'hello']
        finally:
            server.kill()
            listener.kill()
            server.wait()
            listener.wait()
    return float(client.stdout)


@pytest.mark.parametrize('delay_ms', [0, 40])
def test_a_round_trip_takes_two_delays(namespaces, tmp_path, delay_ms):
    with open(tmp_path / 'hub.log', 'w+') as log:
        hub = start_hub(namespaces, delay_ms, log)
        try:
            trip = round_trip_ms(namespaces, tmp_path)
        finally:
            hub.terminate()
            hub.wait(timeout=10)
        assert hub.returncode == 0, log_of(log)
    # at least the two delays; the upper bound leaves room for a loaded machine
    assert 2 * delay_ms <= trip < 2 * delay_ms + 30, trip
    # the TAPs went with the hub
    time.sleep(0.2)
    links = subprocess.run(['ip', '-n', namespaces['a'], 'link', 'show'],
                           capture_output=True, text=True, check=True).stdout
    assert f'{namespaces["a"]}e' not in links, links


@pytest.mark.parametrize('args, message', [
    (['--delay-ms', '-1', 'x=y', 'z=w'], "argument --delay-ms: '-1' is not a finite number"),
    (['--delay-ms', 'nan', 'x=y', 'z=w'], "argument --delay-ms: 'nan' is not a finite number"),
    (['x=y'], "a hub needs at least 2, got 'x=y' alone"),
    (['x', 'z=w'], "argument TAP=NAMESPACE: 'x' is not TAP=NAMESPACE"),
    (['x' * 16 + '=y', 'z=w'], f"{'x' * 16!r} is not an interface name"),
    (['x=y', 'x=w'], "TAP 'x' is given twice"),
])
def test_bad_input_is_a_one_line_error(args, message):
    done = subprocess.run([sys.executable, HUB, *args], capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stdout == '' and done.stderr.count('\n') == 1, done.stderr
    assert message in done.stderr, done.stderr


def test_a_missing_namespace_is_a_one_line_error():
    if os.geteuid() != 0 or not os.path.exists('/dev/net/tun'):
        pytest.skip('making a TAP needs root and /dev/net/tun')
    tap = f'sbh{os.getpid() % 10000}x'
    done = subprocess.run([sys.executable, HUB, f'{tap}=sbh_no_such_ns', f'{tap}y=other'],
                          capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.count('\n') == 1, done.stderr
    assert f"cannot move {tap!r} to namespace 'sbh_no_such_ns'" in done.stderr, done.stderr
    links = subprocess.run(['ip', 'link', 'show'], capture_output=True, text=True).stdout
    assert tap not in links, links
