"""benchd, bench devsim and bench web as processes in a scratch folder, for the Python tests
(the browser test, the console's load test): started as a technician would, each one's first
lines read for its address, all stopped with SIGTERM at the end."""
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time


class Bench:
    """The processes of one test and its scratch folder; a context manager that stops them."""

    def __init__(self, bench, benchd, source):
        self.bench, self.benchd, self.source = bench, benchd, source
        self.work = tempfile.mkdtemp(prefix="bench-web-")
        os.symlink(f"{source}/configs/devices", f"{self.work}/devices")
        self.processes = []
        self.daemons = {}  # benchd processes by name

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        for p in reversed(self.processes):
            p.send_signal(signal.SIGTERM)
        for p in reversed(self.processes):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        shutil.rmtree(self.work, ignore_errors=True)

    def start(self, args):
        """Starts a program; its standard error goes to a file of the scratch folder (a pipe
        nobody reads would fill and block it), which an error quotes."""
        err = open(f"{self.work}/{len(self.processes)}.err", "w", encoding="utf-8")
        p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=err, text=True)
        p.err_file = err.name
        self.processes.append(p)
        return p

    @staticmethod
    def line(process, what, timeout=30):
        """The next line the process prints, within `timeout` seconds."""
        deadline = time.time() + timeout
        while time.time() < deadline:
            line = process.stdout.readline()
            if line:
                return line.strip()
            if process.poll() is not None:
                break
        with open(process.err_file, encoding="utf-8", errors="replace") as f:
            err = f.read()[-2000:]
        raise AssertionError(f"{what} printed nothing (exit {process.poll()}): {err}")

    def write(self, name, text):
        path = f"{self.work}/{name}"
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        return path

    def devsim(self, time_scale):
        """bench devsim on free ports, and a bench config for them: (its file, the ports)."""
        p = self.start([self.bench, "devsim", "--bench", f"{self.source}/configs/bench.sim.yaml",
                        "--time-scale", str(time_scale), "--json"])
        ports = {}
        for _ in range(4):
            e = json.loads(self.line(p, "bench devsim"))
            ports[e["device"]] = int(e["address"].rsplit(":", 1)[1])
        with open(f"{self.source}/configs/bench.devsim.yaml", encoding="utf-8") as f:
            text = f.read()
        for device, default in [("turntable", 15021), ("chamber", 15022), ("power", 15023),
                                ("imu", 29536)]:
            text = text.replace(f"127.0.0.1:{default}", f"127.0.0.1:{ports[device]}")
        # A chamber stable for 30 s instead of 300: the campaigns' soaks stay as they are.
        text = text.replace("stable_time_s: 300", "stable_time_s: 30")
        return self.write("bench.devsim.yaml", text), ports

    def daemon(self, name, bench, extra=""):
        """benchd `name` on the bench config `bench`; returns its socket."""
        config = self.write(f"{name}/benchd.yaml", f"bench: {bench}\ndata_dir: data\n{extra}")
        p = self.start([self.benchd, "--config", config])
        self.daemons[name] = p
        line = self.line(p, f"benchd {name}")
        assert line.startswith("socket "), line
        return line[len("socket "):]

    def web(self, config):
        """bench web with the config text `config` (no tokens: it makes them beside the config,
        tokens() reads them); returns (its process, its URL)."""
        p = self.start([self.bench, "web", "--config", self.write("web.yaml", config)])
        line = self.line(p, "bench web")
        assert line.startswith("web http"), line
        tokens = self.line(p, "bench web's tokens")
        assert tokens.startswith("tokens: "), tokens
        return p, line[len("web "):]

    def tokens(self):
        """The viewer's and the operator's tokens that bench web made: {"viewer_token": ...,
        "operator_token": ...}."""
        with open(f"{self.work}/web-tokens.yaml", encoding="utf-8") as f:
            return dict(line.strip().split(": ", 1) for line in f
                        if line.strip() and not line.startswith("#"))
