#!/usr/bin/python3
"""The web console under load (bounded, loopback): STREAMS open pages' event streams on bench
web for WARMUP and then SECONDS while benchd runs a campaign on the in-process simulation. Measures what the
daemon's other clients see (a status call on a new connection every 0.1 s: p50, p99, max), what
a page sees (bench web's /api/state the same way), the updates every stream received, and bench
web's memory (VmRSS every second: first and last quarter's means, peak). Prints the figures and
fails when the daemon's p99 passes 50 ms, a stream stalls or ends, or the memory grows by more
than 2 MB from the first quarter to the last of the measured SECONDS.

The warm-up is the campaign's first calibration and trials: every kind of update has then reached
every stream. bench web's memory steps up by about 6 MB in that time (the 100 threads of 50
streams touch their stacks, the allocator's arenas take their working size) and then stays flat:
the check is on the measured time after it.

Usage: web_load.py --bench BIN --benchd BIN --source DIR [--streams 50] [--warmup 60]
                   [--seconds 60]
"""
import argparse
import json
import os
import socket
import statistics
import sys
import threading
import time
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "bench"))
from bench_processes import Bench  # noqa: E402


def status_ms(socket_path):
    """One status call on a new connection to benchd, as `bench status` makes it [ms]."""
    start = time.perf_counter()
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.settimeout(10)
        s.connect(socket_path)
        s.sendall(b'{"call": "status"}\n')
        reply = b""
        while not reply.endswith(b"\n"):
            chunk = s.recv(65536)
            if not chunk:
                raise AssertionError("benchd closed the connection")
            reply += chunk
    assert json.loads(reply)["ok"], reply
    return 1000 * (time.perf_counter() - start)


def page_ms(url, token):
    start = time.perf_counter()
    request = urllib.request.Request(url + "api/state?bench=0",
                                     headers={"Authorization": f"Bearer {token}"})
    with urllib.request.urlopen(request, timeout=10) as r:
        json.loads(r.read())
    return 1000 * (time.perf_counter() - start)


class Stream(threading.Thread):
    """One open page: reads its event stream and counts the updates."""

    def __init__(self, port, token, stop):
        super().__init__(daemon=True)
        self.port, self.token, self.stop = port, token, stop
        self.updates, self.error, self.last = 0, None, 0.0

    def run(self):
        try:
            with socket.create_connection(("127.0.0.1", self.port), timeout=20) as s:
                s.sendall(b"GET /api/events?bench=0 HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                          b"Authorization: Bearer " + self.token.encode() + b"\r\n\r\n")
                while not self.stop.is_set():
                    chunk = s.recv(65536)
                    if not chunk:
                        self.error = "the stream ended"
                        return
                    self.updates += chunk.count(b"event: update\n")
                    self.last = time.time()
        except OSError as e:
            self.error = str(e)


def rss_mb(pid):
    with open(f"/proc/{pid}/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return 0.0


def percentile(values, p):
    values = sorted(values)
    return values[min(len(values) - 1, int(p / 100 * len(values)))]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--bench", required=True)
    p.add_argument("--benchd", required=True)
    p.add_argument("--source", required=True)
    p.add_argument("--streams", type=int, default=50)
    p.add_argument("--warmup", type=float, default=60)
    p.add_argument("--seconds", type=float, default=60)
    a = p.parse_args()
    with Bench(a.bench, a.benchd, a.source) as bench:
        daemon = bench.daemon("sim", f"{a.source}/configs/bench.sim.yaml")
        web, url = bench.web(f"listen: 127.0.0.1:0\nmax_streams: {a.streams + 14}\nbenches:\n"
                             f"  - {{name: sim, daemon: {daemon}, campaigns: "
                             f"{a.source}/configs/campaigns}}\n")
        port = int(url.rsplit(":", 1)[1].strip("/"))
        viewer = bench.tokens()["viewer_token"]
        # A campaign longer than the load, so that every poll brings a new status.
        campaign = f"{a.source}/configs/campaigns/paper-all.yaml"
        files = {}
        for name in os.listdir(f"{a.source}/configs/campaigns"):
            with open(f"{a.source}/configs/campaigns/{name}", encoding="utf-8") as f:
                files[f"{a.source}/configs/campaigns/{name}"] = f.read()
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
            s.connect(daemon)
            s.sendall((json.dumps({"call": "submit", "file": campaign, "files": files}) + "\n")
                      .encode())
            assert json.loads(s.makefile().readline())["ok"]
        time.sleep(2)
        stop = threading.Event()
        streams = [Stream(port, viewer, stop) for _ in range(a.streams)]
        for s in streams:
            s.start()
        time.sleep(1)
        rss_start = rss_mb(web.pid)
        time.sleep(a.warmup)
        daemon_ms, console_ms, rss = [], [], []
        start = time.time()
        next_rss = start
        while time.time() - start < a.seconds:
            daemon_ms.append(status_ms(daemon))
            console_ms.append(page_ms(url, viewer))
            if time.time() >= next_rss:
                rss.append(rss_mb(web.pid))
                next_rss += 1.0
            time.sleep(0.1)
        stalled = [s for s in streams if s.error or time.time() - s.last > 5]
        stop.set()
        quarter = max(1, len(rss) // 4)
        first, last = statistics.mean(rss[:quarter]), statistics.mean(rss[-quarter:])
        updates = [s.updates for s in streams]
        print(f"{a.streams} event streams on bench web for {a.warmup:.0f} s, then {a.seconds:.0f} s "
              f"measured; benchd running paper-all on the in-process simulation")
        print(f"benchd status on a new connection: {len(daemon_ms)} calls, p50 "
              f"{percentile(daemon_ms, 50):.1f} ms, p99 {percentile(daemon_ms, 99):.1f} ms, max "
              f"{max(daemon_ms):.1f} ms")
        print(f"bench web /api/state: p50 {percentile(console_ms, 50):.1f} ms, p99 "
              f"{percentile(console_ms, 99):.1f} ms, max {max(console_ms):.1f} ms")
        print(f"updates per stream: min {min(updates)}, max {max(updates)} "
              f"({min(updates) / (a.warmup + a.seconds):.1f} a second); {len(stalled)} streams stalled")
        print("bench web VmRSS every 10 s [MB]: " + " ".join(f"{m:.1f}" for m in rss[::10]))
        print(f"bench web VmRSS: {rss_start:.1f} MB with the streams open, then over the measured "
              f"time first quarter {first:.1f} MB, last quarter {last:.1f} MB, peak "
              f"{max(rss):.1f} MB")
        ok = percentile(daemon_ms, 99) < 50 and not stalled and last - first < 2
        print("web load: " + ("passed" if ok else "FAILED"))
        return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
