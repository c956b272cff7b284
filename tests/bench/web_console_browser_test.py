#!/usr/bin/python3
"""The web console in a real browser (headless Chromium driven by Selenium), against two benchd
on the simulated bench: one on the in-process simulation (paper-table1, fast on its virtual
clock), one against `bench devsim` at 50 times real time (a chamber fault injected the way a
third party would, through the simulator's Modbus fault block).

The technician's night: open the bench page; submit paper-table1 through the queue page after
reading its plan; see the trial numbers advance; pause and see the bench safe; resume; on the
devsim bench see a chamber fault suspend the campaign with the chamber as its cause, clear it
and see that campaign finish; see paper-table1 finish and open its report from the history page.
The console is signed in to with the operator's token (the link bench web prints at its first
start); a page of another origin, in the same browser, tries to pause the campaign and cannot.
Screenshots at 1280x800 and 800x1200 are written to --artifacts.

Usage: console_browser_test.py --bench BIN --benchd BIN --source DIR --artifacts DIR
"""
import argparse
import http.server
import json
import os
import re
import shutil
import signal
import socket
import struct
import sys
import tempfile
import threading
import time

from selenium import webdriver
from selenium.common.exceptions import StaleElementReferenceException, TimeoutException
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select, WebDriverWait

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_processes import Bench  # noqa: E402

TIME_SCALE = 50


def modbus_fault(port, kind):
    """Writes the simulator's fault block (docs/device-profiles.md "Simulator control"): kind,
    parameter, count 0 (until cleared), with Modbus TCP function 16 at register 0xFF00."""
    values = [kind, 0, 0]
    pdu = struct.pack(">BHHB", 16, 0xFF00, len(values), 2 * len(values))
    pdu += b"".join(struct.pack(">H", v) for v in values)
    frame = struct.pack(">HHHB", 1, 0, len(pdu) + 1, 1) + pdu
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(frame)
        reply = s.recv(260)
    assert len(reply) >= 8 and reply[7] == 16, f"fault block not written: {reply!r}"


def daemon_status(socket_path):
    """benchd's status, read over its socket as `bench status` does."""
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.settimeout(10)
        s.connect(socket_path)
        s.sendall(b'{"call": "status"}\n')
        return json.loads(s.makefile().readline())


# A page of another origin that tries, in the technician's browser, to pause the campaign: with
# the console's header (a preflight), with and without the browser's cookie, and as a request
# that needs no preflight (its reply unreadable, but sent).
FOREIGN_PAGE = """<!doctype html><title>loading</title><script>
const url = %s + 'api/pause?bench=0';
const attempts = [
  {method: 'POST', credentials: 'include', body: '{}',
   headers: {'Content-Type': 'application/json', 'X-Bench-Console': '1'}},
  {method: 'POST', credentials: 'omit', body: '{}',
   headers: {'Content-Type': 'application/json', 'X-Bench-Console': '1'}},
  {method: 'POST', mode: 'no-cors', credentials: 'include', body: '{}',
   headers: {'Content-Type': 'text/plain'}},
];
Promise.allSettled(attempts.map((a) => fetch(url, a))).then((results) => {
  document.title = 'done: ' + results.map((r) => r.status === 'fulfilled'
    ? (r.value.type === 'opaque' ? 'opaque' : String(r.value.status)) : 'refused').join(' ');
});
</script>"""


def foreign_site(console_url):
    """An HTTP server on another port of loopback (another origin) serving FOREIGN_PAGE; returns
    (the server, its page's URL)."""
    page = (FOREIGN_PAGE % json.dumps(console_url)).encode()

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(page)))
            self.end_headers()
            self.wfile.write(page)

        def log_message(self, *args):
            pass

    server = http.server.HTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


class Console:
    """The browser, with the waits a technician does by eye."""

    def __init__(self, url, artifacts):
        options = webdriver.ChromeOptions()
        self.profile = tempfile.mkdtemp(prefix="bench-web-chromium-")
        for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
                  f"--user-data-dir={self.profile}"]:
            options.add_argument(a)
        options.binary_location = "/usr/bin/chromium"
        self.driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
        self.driver.set_window_size(1280, 800)
        self.url = url
        self.artifacts = artifacts

    def close(self):
        self.driver.quit()
        shutil.rmtree(self.profile, ignore_errors=True)

    def text(self, element_id):
        return self.driver.find_element(By.ID, element_id).text

    def wait(self, condition, what, timeout=120):
        try:
            return WebDriverWait(self.driver, timeout, poll_frequency=0.1).until(
                lambda d: condition())
        except TimeoutException:
            self.shot("failure")
            raise AssertionError(f"timed out waiting for {what}; state '{self.text('state')}', "
                                 f"trial '{self.text('trial')}', "
                                 f"message '{self.text('message')}'") from None

    def wait_state(self, state, timeout=120):
        self.wait(lambda: self.text("state") == state, f"state {state}", timeout)

    def view(self, name):
        self.driver.find_element(By.CSS_SELECTOR, f'nav a[data-view="{name}"]').click()
        self.wait(lambda: self.driver.find_element(By.ID, f"view-{name}").is_displayed(),
                  f"the {name} view")

    def bench(self, name):
        select = Select(self.driver.find_element(By.ID, "bench-select"))
        select.select_by_visible_text(name)

    def confirm(self):
        self.wait(lambda: self.driver.find_element(By.ID, "confirm").is_displayed(),
                  "the confirmation")
        self.driver.find_element(By.ID, "confirm-yes").click()

    def click(self, element_id):
        button = self.driver.find_element(By.ID, element_id)
        self.wait(button.is_enabled, f"{element_id} enabled", 30)
        button.click()

    def shot(self, name, sizes=((1280, 800), (800, 1200))):
        for w, h in sizes:
            self.driver.set_window_size(w, h)
            time.sleep(0.3)  # the charts redraw on resize
            self.driver.save_screenshot(os.path.join(self.artifacts, f"{name}-{w}x{h}.png"))
        self.driver.set_window_size(1280, 800)

    def submit(self, campaign, shot=None):
        """Plans and submits a campaign from the queue page; `shot` names a screenshot of the
        plan before it is submitted."""
        self.view("queue")
        self.wait(lambda: campaign in [o.text for o in Select(
            self.driver.find_element(By.ID, "campaign-file")).options], f"{campaign} offered")
        Select(self.driver.find_element(By.ID, "campaign-file")).select_by_visible_text(campaign)
        self.driver.find_element(By.ID, "btn-plan").click()
        self.wait(lambda: "valid" in self.text("plan"), f"the plan of {campaign}", 60)
        plan = self.text("plan")
        if shot:
            self.shot(shot, sizes=((1280, 800),))
        self.driver.find_element(By.ID, "btn-submit").click()
        self.confirm()
        self.wait(lambda: "queued" in self.text("message"), f"{campaign} queued", 60)
        return plan


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--bench", required=True)
    p.add_argument("--benchd", required=True)
    p.add_argument("--source", required=True)
    p.add_argument("--artifacts", required=True)
    a = p.parse_args()
    os.makedirs(a.artifacts, exist_ok=True)
    console = None
    with Bench(a.bench, a.benchd, a.source) as bench:
        try:
            devsim_bench, ports = bench.devsim(TIME_SCALE)
            sim = bench.daemon("sim", f"{a.source}/configs/bench.sim.yaml")
            devsim = bench.daemon("devsim", devsim_bench, f"time_scale: {TIME_SCALE}\n"
                                  "suspend: {clear_s: 20, probe_s: 2}\n")
            _, url = bench.web(f"""listen: 127.0.0.1:0
poll_s: 0.25
benches:
  - name: sim
    daemon: {sim}
    campaigns: {a.source}/configs/campaigns
  - name: devsim
    daemon: {devsim}
    campaigns: {a.source}/tests/bench/campaigns
""")
            console = Console(url, a.artifacts)
            # The operator's sign-in link, as bench web prints it at its first start.
            console.driver.get(url + "#token=" + bench.tokens()["operator_token"])
            console.wait_state("idle", 30)
            assert "signed in as operator" in console.text("role"), console.text("role")
            console.shot("bench-idle", sizes=((1280, 800),))

            # paper-table1 through the queue page, after its plan.
            plan = console.submit("paper-table1.yaml", shot="queue-plan")
            assert "paper-table1" in plan and "table1-cold" in plan and "table1-warm" in plan, plan
            print(f"plan: {plan.splitlines()[0]}")
            console.view("bench")
            console.wait_state("running", 60)

            # The trial numbers advance.
            seen = []
            def units():
                m = re.match(r"(\d+) of (\d+)", console.text("units"))
                return int(m.group(1)) if m else -1
            console.wait(lambda: units() >= 4, "four trials and records done", 180)
            seen.append(console.text("trial"))
            start_units = units()
            console.wait(lambda: units() > start_units, "one more trial", 120)
            seen.append(console.text("trial"))
            print(f"trials advance: {seen}, {console.text('units')}")
            console.shot("bench-running")
            console.view("plots")
            time.sleep(1)
            console.shot("plots")
            console.view("bench")

            # Pause: the bench is made safe and says since when.
            console.click("btn-pause")
            console.confirm()
            console.wait_state("paused", 60)
            # Every axis stopped (the bench's stop command, mode abort) or switched off.
            console.wait(lambda: "moving" not in console.text("axes") and
                         all(("abort" in row or "off" in row) for row in
                             console.text("axes").splitlines()),
                         "the turntable stopped", 30)
            console.wait(lambda: "paused since" in console.text("suspension"), "paused since", 30)
            print(f"paused: {console.text('suspension')}; turntable {console.text('axes')!r}")
            console.shot("bench-paused")
            console.click("btn-resume")
            console.confirm()
            console.wait_state("running", 60)

            # A page of another origin in the same browser (signed in) cannot pause it.
            site, foreign = foreign_site(url)
            try:
                console.driver.switch_to.new_window("tab")
                console.driver.get(foreign)
                console.wait(lambda: console.driver.title.startswith("done"),
                             "the foreign page's attempts", 30)
                attempts = console.driver.title
                console.driver.close()
                console.driver.switch_to.window(console.driver.window_handles[0])
            finally:
                site.shutdown()
            status = daemon_status(sim)
            assert status["state"] != "paused", (attempts, status)
            # Both that need a preflight never leave the browser; the third is refused unread.
            assert attempts.split()[1:3] == ["refused", "refused"], attempts
            print(f"a page of another origin: {attempts}; the campaign {status['state']}")

            # The devsim bench: a chamber that stops answering suspends its campaign.
            console.bench("devsim")
            console.wait_state("idle", 30)
            console.submit("daemon-warm.yaml")
            console.view("bench")
            console.wait_state("running", 60)
            console.wait(lambda: console.text("trial").startswith("2 of"), "the second trial", 120)
            modbus_fault(ports["chamber"], 1)
            console.wait_state("suspended", 60)
            cause = console.text("suspension")
            assert "chamber" in cause, cause
            print(f"suspended: {cause}")
            console.shot("bench-suspended")
            modbus_fault(ports["chamber"], 0)
            console.wait_state("idle", 180)
            console.view("history")
            console.wait(lambda: "complete" in console.text("history-table"), "daemon-warm complete")
            # Then benchd itself stops answering (SIGSTOP): the page says since when, and carries on
            # by itself once it answers again (SIGCONT).
            os.kill(bench.daemons["devsim"].pid, signal.SIGSTOP)
            try:
                console.wait(lambda: "unreachable since" in console.text("banner-unreachable"),
                             "the unreachable banner", 30)
                print(f"banner: {console.text('banner-unreachable')}")
                console.shot("bench-unreachable", sizes=((1280, 800),))
            finally:
                os.kill(bench.daemons["devsim"].pid, signal.SIGCONT)
            console.wait(lambda: not console.driver.find_element(
                By.ID, "banner-unreachable").is_displayed(), "the daemon back", 30)

            # paper-table1 finishes; its report opens from the history page.
            console.bench("sim")
            console.view("history")
            console.wait(lambda: "complete" in console.text("history-table"),
                         "paper-table1 complete", 300)
            # The report link is there once the history says the report exists (benchd writes it
            # after the campaign ends): the details are asked for again until they show it.
            def report_link():
                try:
                    links = console.driver.find_elements(By.CSS_SELECTOR, "a.report-link")
                    if links:
                        return links[0]
                    console.driver.find_element(By.CSS_SELECTOR, "button.details").click()
                except StaleElementReferenceException:
                    pass  # the history was drawn again meanwhile
                return None
            console.wait(report_link, "the report link in the campaign's details", 120)
            detail = console.text("history-detail")
            assert "paper-table1" in detail and "complete" in detail, detail
            console.shot("history")
            console.driver.find_element(By.CSS_SELECTOR, "a.report-link").click()
            console.driver.switch_to.window(console.driver.window_handles[-1])
            console.wait(lambda: "paper-table1" in console.driver.page_source, "the report", 30)
            assert "Table 1" in console.driver.page_source
            console.shot("report", sizes=((1280, 800),))
            print("report opened from the history page")
            print("console browser test: passed")
            return 0
        finally:
            if console is not None:
                console.close()


if __name__ == "__main__":
    sys.exit(main())
