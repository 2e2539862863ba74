# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: the live ROS graph at bus load (issue 11).

Set-up, as a user would run it: can_ingest on a live python-can ``udp_multicast`` bus inside a
private network namespace (``unshare -n``, root; multicast on loopback reaches only these
processes), the estimator and the advisor, as three processes (their console scripts) and as
the single-process ``suite``. Another process sends J1939 frames at ``--rates`` frames/s: the
first seconds of the bundled field-test bag at their own pace (CCVS1 10 Hz, EEC1, ETC2, ...)
plus proprietary-B filler frames (PGN 0xFF20-0xFF2F, SA 0x31, which no decoder table holds)
up to the rate, as on a busy truck bus; the node's bit rate is 1 Mbit/s (4,000 frames/s do not
fit on 500 kbit/s). This process subscribes to ``advice/safe_distance`` (stamped with the
CCVS1 frame's receive time) and times CCVS1 send -> advice arrival.

Printed per layout and rate: latency p50 / p99 / max (ms) over the advice after ``--warmup-s``,
CPU of each process (% of one core, /proc/<pid>/stat over the measured window), peak RSS
(VmHWM, MB) and frames lost (sent minus what can_ingest counted, and can_ingest's own
``frames_lost``). Targets: p99 <= 50 ms at 4,000 frames/s; three nodes < 50 % of one core
together; three nodes <= 300 MB together, suite <= 150 MB.

Usage: ``python benchmarks/bench_live.py [--rates 1000 4000] [--duration-s 15]
[--layouts three suite]`` (as root; it re-runs itself in a network namespace).
"""

import argparse
import bisect
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parent.parent
INNER = 'BRAKE_MONITOR_BENCH_LIVE_NETNS'
GROUP = '239.74.163.2'
SETUP = 'ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo'
BAG = ROOT / 'bags' / 'steep_short'
CCVS1 = 0xFEF1
NODES = ('can_ingest', 'estimator', 'advisor')
MODULES = {'can_ingest': 'can_ingest_node', 'estimator': 'estimator_node',
           'advisor': 'advisor_node', 'suite': 'suite'}
BITRATE = 1_000_000
TICK_S = 0.001
VERBOSE = bool(os.environ.get('BENCH_LIVE_VERBOSE'))


# -- the sender process --------------------------------------------------------------------

def schedule(rate, duration_s):
    """Return ``[(offset s, arbitration id, data)]``: bag frames plus filler up to ``rate``."""
    sys.path.insert(0, str(ROOT))
    from brake_monitor.sources.bag import BagFrameReader
    frames = []
    t0 = None
    for f in BagFrameReader(BAG):
        if f.is_error or not f.is_extended:
            continue
        t0 = f.timestamp if t0 is None else t0
        if f.timestamp - t0 > duration_s:
            break
        frames.append((f.timestamp - t0, f.arbitration_id, bytes(f.data)))
    filler = max(int(rate * duration_s) - len(frames), 0)
    for k in range(filler):
        pgn = 0xFF20 + k % 16
        frames.append((k / filler * duration_s, (6 << 26) | (pgn << 8) | 0x31,
                       (k & 0xFFFFFFFF).to_bytes(4, 'little') * 2))
    frames.sort(key=lambda x: x[0])
    return frames


def send(rate, duration_s):
    """Send the schedule paced in TICK_S slots; print JSON: CCVS1 send times, frames sent."""
    import can
    frames = schedule(rate, duration_s)
    ccvs = []
    with can.Bus(interface='udp_multicast', channel=GROUP) as bus:
        start = time.time() + 0.2
        i = 0
        while i < len(frames):
            now = time.time()
            while i < len(frames) and start + frames[i][0] <= now:
                _, ident, data = frames[i]
                if (ident >> 8) & 0x3FFFF == CCVS1:
                    ccvs.append(time.time())
                bus.send(can.Message(arbitration_id=ident, is_extended_id=True, data=data))
                i += 1
            wait = start + frames[i][0] - time.time() if i < len(frames) else 0
            if wait > 0:
                time.sleep(min(wait, TICK_S))
        elapsed = time.time() - start
    print(json.dumps({'ccvs1': ccvs, 'sent': len(frames), 'elapsed_s': elapsed}))


# -- measuring -----------------------------------------------------------------------------

def cpu_s(pid):
    """Return user + system CPU seconds of process ``pid``."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def thread_cpu_s(pid):
    """Return {thread name (comm) and id: user + system CPU s} of every thread of ``pid``."""
    out = {}
    for task in Path(f'/proc/{pid}/task').iterdir():
        try:
            stat = (task / 'stat').read_text()
        except OSError:
            continue
        name = stat[stat.index('(') + 1:stat.rindex(')')]
        fields = stat.rsplit(')', 1)[1].split()
        out[f'{name}/{task.name}'] = (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')
    return out


def vm_hwm_mb(pid):
    """Return the peak resident set (VmHWM) of ``pid`` in MB."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmHWM:'):
            return int(line.split()[1]) / 1024
    return float('nan')


def percentile(values, q):
    """Return the ``q`` quantile (0..1) of ``values`` (nearest rank)."""
    if not values:
        return float('nan')
    s = sorted(values)
    return s[min(len(s) - 1, max(0, int(round(q * len(s) + 0.5)) - 1))]


CODE_ROOT = None  # --code-root: run the nodes of another checkout (a before/after figure)
PY_SPY = None  # --py-spy DIR: sample every node process (py-spy record, all threads)


def start_py_spy(procs, layout, rate, seconds):
    """Start ``py-spy record`` (raw collapsed stacks) on every process; return the Popens."""
    if PY_SPY is None:
        return []
    spy = Path(sys.executable).parent / 'py-spy'
    Path(PY_SPY).mkdir(parents=True, exist_ok=True)
    return [subprocess.Popen([str(spy), 'record', '--format', 'raw', '--threads',
                              '--nonblocking', '--rate', '200', '-d', str(max(int(seconds), 1)),
                              '-o', str(Path(PY_SPY) / f'{layout}_{rate}_{name}.txt'),
                              '-p', str(p.pid)], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
            for name, p in procs.items()]


def start(executable, *ros_args):
    """Start a node executable (its console script if installed) with ``ros_args``."""
    script = Path(sys.executable).parent / executable
    cmd = [str(script)] if script.exists() and CODE_ROOT is None else [
        sys.executable, '-c',
        f'import sys; from brake_monitor.nodes.{MODULES[executable]} import main; '
        'sys.exit(main())']
    return subprocess.Popen(cmd + ['--ros-args', *ros_args], cwd=CODE_ROOT or ROOT,
                            env=dict(os.environ), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def stop(proc):
    """SIGINT, then kill after 10 s."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


LIVE = ('-p', 'source.type:=live', '-p', 'source.interface:=udp_multicast',
        '-p', f'source.channel:={GROUP}', '-p', f'source.bitrate:={BITRATE}',
        '-p', 'diagnostics.period_s:=0.5')


def run_case(layout, rate, duration_s, warmup_s):
    """Run one layout at one rate; return a dict of figures."""
    import rclpy
    from rclpy.qos import QoSProfile
    from brake_monitor.nodes.diagnostics import status_values
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import Range
    rclpy.init()
    node = rclpy.create_node('bench_live_listener')
    arrivals, ingest_values = [], {}

    def on_advice(msg):
        arrivals.append((time.time(), msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9))

    def on_diag(msg):
        for st in msg.status:
            if st.name == 'can_ingest: source':
                ingest_values.update(status_values(st))
    node.create_subscription(Range, 'advice/safe_distance', on_advice, QoSProfile(depth=1000))
    node.create_subscription(DiagnosticArray, '/diagnostics', on_diag, QoSProfile(depth=100))
    if layout == 'suite':
        procs = {'suite': start('suite', *[a.replace('source.', 'can_ingest:source.')
                                           .replace('diagnostics.', 'can_ingest:diagnostics.')
                                           for a in LIVE])}
    else:
        procs = {'estimator': start('estimator'), 'advisor': start('advisor'),
                 'can_ingest': start('can_ingest', *LIVE)}
    try:
        end = time.monotonic() + 60
        while time.monotonic() < end and not (
                ingest_values.get('connected') == 'true' and
                node.count_publishers('advice/safe_distance') and
                (node.count_subscribers('vehicle/measurements') or
                 node.count_subscribers('vehicle/velocity'))):
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(1.0)
        sender = subprocess.Popen([sys.executable, __file__, '--send', str(rate),
                                   '--duration-s', str(duration_s)], stdout=subprocess.PIPE,
                                  text=True)
        t_start = time.monotonic()
        cpu0 = None
        spies = []
        while sender.poll() is None:
            rclpy.spin_once(node, timeout_sec=0.01)
            if cpu0 is None and time.monotonic() - t_start >= warmup_s:
                cpu0 = ({n: cpu_s(p.pid) for n, p in procs.items()}, time.monotonic())
                threads0 = {n: thread_cpu_s(p.pid) for n, p in procs.items()}
                spies = start_py_spy(procs, layout, rate, duration_s - warmup_s - 1.0)
        cpu1 = ({n: cpu_s(p.pid) for n, p in procs.items()}, time.monotonic())
        if VERBOSE and cpu0:
            for n, p in procs.items():
                now = thread_cpu_s(p.pid)
                busy = sorted(((now[t] - threads0[n].get(t, 0.0)) / (cpu1[1] - cpu0[1]) * 100, t)
                              for t in now)[::-1][:6]
                print(f'  {n} threads: ' + ', '.join(f'{t} {v:.1f} %' for v, t in busy))
        sent = json.loads(sender.communicate()[0])
        end = time.monotonic() + 3.0
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        hwm = {n: vm_hwm_mb(p.pid) for n, p in procs.items()}
        for spy in spies:
            spy.wait(30)
    finally:
        for p in procs.values():
            stop(p)
        node.destroy_node()
        rclpy.try_shutdown()
    ccvs = sent['ccvs1']
    t_first = ccvs[0] if ccvs else 0.0
    latencies = []
    for arrival, stamp in arrivals:
        i = bisect.bisect_right(ccvs, stamp + 1e-3) - 1  # the CCVS1 sent just before the stamp
        if i >= 0 and stamp - ccvs[i] < 0.005 and ccvs[i] - t_first >= warmup_s:
            latencies.append((arrival - ccvs[i]) * 1e3)
            if VERBOSE and latencies[-1] > 50.0:
                print(f'  late advice: CCVS1 at {ccvs[i] - t_first:.2f} s, '
                      f'{latencies[-1]:.1f} ms', flush=True)
    window = cpu1[1] - cpu0[1] if cpu0 else float('nan')
    cpu = {n: 100.0 * (cpu1[0][n] - cpu0[0][n]) / window for n in procs} if cpu0 else {}
    received = int(ingest_values.get('frames', 0))
    return {'layout': layout, 'rate': rate, 'sent': sent['sent'],
            'send_rate': sent['sent'] / sent['elapsed_s'], 'received': received,
            'lost': sent['sent'] - received, 'frames_lost': ingest_values.get('frames_lost'),
            'rcvbuf_s': ingest_values.get('receive_buffer_s'), 'advice': len(latencies),
            'p50': percentile(latencies, 0.5), 'p99': percentile(latencies, 0.99),
            'max': max(latencies) if latencies else float('nan'), 'cpu': cpu, 'hwm': hwm}


def report(r):
    """Print one result."""
    cpu = ', '.join(f'{n} {v:.1f} %' for n, v in r['cpu'].items())
    hwm = ', '.join(f'{n} {v:.0f}' for n, v in r['hwm'].items())
    print(f"{r['layout']:>6} {r['rate']:>5} frames/s (sent {r['send_rate']:.0f}/s): latency "
          f"p50 {r['p50']:.1f} ms, p99 {r['p99']:.1f} ms, max {r['max']:.1f} ms "
          f"({r['advice']} advice); CPU {cpu} (total {sum(r['cpu'].values()):.1f} %); "
          f"VmHWM MB {hwm} (total {sum(r['hwm'].values()):.0f}); frames lost "
          f"{r['lost']} of {r['sent']} (can_ingest frames_lost {r['frames_lost']}, "
          f"receive buffer {r['rcvbuf_s']} s)", flush=True)


def main():
    """Parse arguments; re-run inside a network namespace; run every case."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--rates', type=int, nargs='+', default=[1000, 4000])
    parser.add_argument('--duration-s', type=float, default=15.0)
    parser.add_argument('--warmup-s', type=float, default=3.0)
    parser.add_argument('--layouts', nargs='+', default=['three', 'suite'],
                        choices=['three', 'suite'])
    parser.add_argument('--code-root', help='run the nodes of this checkout (python -c there)')
    parser.add_argument('--py-spy', metavar='DIR',
                        help='profile every node with py-spy (pip install py-spy) into DIR')
    parser.add_argument('--send', type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    global CODE_ROOT, PY_SPY
    CODE_ROOT = args.code_root
    PY_SPY = args.py_spy
    if args.send:
        send(args.send, args.duration_s)
        return 0
    if not os.environ.get(INNER):
        inner = f'{SETUP} && exec {sys.executable} {Path(__file__).resolve()} ' + \
            ' '.join(sys.argv[1:])
        env = dict(os.environ, **{INNER: '1'})
        env.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='bench_live_roslog_'))
        return subprocess.call(['unshare', '-n', 'sh', '-c', inner], env=env)
    sys.path.insert(0, str(ROOT))
    print(f'bench_live: {args.duration_s:g} s per case, first {args.warmup_s:g} s not '
          f'measured; {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}; nodes of '
          f'{CODE_ROOT or ROOT}', flush=True)
    results = []
    for layout in args.layouts:
        for rate in args.rates:
            results.append(run_case(layout, rate, args.duration_s, args.warmup_s))
            report(results[-1])
    return 0


if __name__ == '__main__':
    sys.exit(main())
