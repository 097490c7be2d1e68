"""What tests/grading/test_report.py checks the junit and html formats with: the structure a
JUnit file of `shadepipe grade` has (there is no JSON Schema for XML; api/schema/junit.xsd
says the same for validators), a PNG reader for the screenshot, and headless Chromium
with a proxy that records every connection the browser tries."""

import re
import shutil
import socket
import struct
import subprocess
import threading
import zlib

# The JUnit structure (server/grading/grade_junit.cpp): element -> (its attributes, exactly;
# the children it may have, in this order, as (tag, least, most)).
JUNIT = {
    "testsuites": ({"name", "tests", "failures", "errors", "skipped", "time"},
                   [("testsuite", 0, None)]),
    "testsuite": ({"name", "tests", "failures", "errors", "skipped", "time"},
                  [("properties", 1, 1), ("testcase", 0, None)]),
    "properties": (set(), [("property", 0, None)]),
    "property": ({"name", "value"}, []),
    "testcase": ({"name", "classname", "time"},
                 [("failure|error", 0, 1), ("system-out", 1, 1)]),
    "failure": ({"message", "type"}, []),
    "error": ({"message", "type"}, []),
    "system-out": (set(), []),
}
TIME = re.compile(r"^[0-9]+\.[0-9]{3}$")
COUNT = re.compile(r"^[0-9]+$")


def check_junit(element, path="testsuites"):
    """Fails (AssertionError naming the element) unless `element` and everything under it
    follow JUNIT: exact attribute sets, children in order and number, counts and times as
    numbers, and each testsuite's counts those of its testcases."""
    assert element.tag in JUNIT, f"{path}: unexpected element <{element.tag}>"
    attributes, children = JUNIT[element.tag]
    assert set(element.attrib) == attributes, f"{path}: attributes {sorted(element.attrib)}"
    if "time" in attributes:
        assert TIME.match(element.get("time")), f"{path}: time {element.get('time')!r}"
    for count in ("tests", "failures", "errors", "skipped"):
        if count in attributes:
            assert COUNT.match(element.get(count)), f"{path}: {count} {element.get(count)!r}"
    kids = list(element)
    i = 0
    for tags, least, most in children:
        n = 0
        while i < len(kids) and kids[i].tag in tags.split("|"):
            check_junit(kids[i], f"{path}/{kids[i].tag}[{n}]")
            i += 1
            n += 1
        assert n >= least and (most is None or n <= most), f"{path}: {n} <{tags}>"
    assert i == len(kids), f"{path}: unexpected <{kids[i].tag}> at child {i}"
    if element.tag in ("testsuite", "testsuites"):
        cases = element.findall(".//testcase")
        assert int(element.get("tests")) == len(cases), path
        assert int(element.get("failures")) == sum(c.find("failure") is not None for c in cases)
        assert int(element.get("errors")) == sum(c.find("error") is not None for c in cases)
        assert element.get("skipped") == "0", path
    if element.tag == "system-out" or element.tag in ("failure", "error"):
        assert element.text, f"{path}: empty"


def png_pixels(data):
    """(width, height, rows of RGBA tuples) of an 8-bit RGB or RGBA, non-interlaced PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, color, _, _, interlace = header
    assert depth == 8 and color in (2, 6) and interlace == 0, header
    bpp = 3 if color == 2 else 4
    raw, stride, rows, prev = zlib.decompress(idat), width * bpp, [], bytearray(width * bpp)
    for y in range(height):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b, c = prev[x], prev[x - bpp] if x >= bpp else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x:x + bpp]) + ((255,) if bpp == 3 else ()) for x in range(0, stride, bpp)])
        prev = line
    return width, height, rows


def chromium():
    """The headless browser's path, or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


# Chromium's own services, which it calls whatever page it shows (the component updater,
# the sign-in check) and which no flag turns off in Debian's build: set apart from what the
# page asks for. The page's own requests are anything else; the control test shows that one
# is seen.
BROWSER_HOSTS = re.compile(r"(^|\.)(google\.com|googleapis\.com|gvt1\.com|gstatic\.com)$")
REQUEST_HOST = re.compile(r"^(?:CONNECT ([^ :]+)|[A-Z]+ [a-z]+://([^/: ]+))")


class ConnectionLog:
    """A TCP listener on 127.0.0.1 that the browser is told is its HTTP proxy: every request
    the page makes (to any host, loopback included) arrives here first and is recorded with
    its first line, then refused."""

    def __init__(self):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.port = self.sock.getsockname()[1]
        self.requests = []
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            with conn:
                conn.settimeout(5)
                try:
                    first = conn.recv(4096).split(b"\r\n", 1)[0].decode("latin-1")
                except OSError:
                    first = "?"
                self.requests.append(first)
                try:
                    conn.sendall(b"HTTP/1.1 403 Forbidden\r\nContent-Length: 0\r\nConnection: close\r\n\r\n")
                except OSError:
                    pass

    def page_requests(self):
        """The requests but those of Chromium's own services (BROWSER_HOSTS)."""
        def host(first):
            m = REQUEST_HOST.match(first)
            return (m.group(1) or m.group(2)) if m else ""
        return [r for r in self.requests if not BROWSER_HOSTS.search(host(r))]

    def close(self):
        self.sock.close()


def run_chromium(url, proxy_port, profile, *extra, timeout=120):
    """Runs headless Chromium on `url` with the network off (every host name unresolvable,
    every request through the recording proxy, no background traffic), its profile in the
    folder `profile`, and returns the finished process (stdout: what --dump-dom printed)."""
    args = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
            "--no-default-browser-check", "--disable-background-networking", "--disable-sync",
            "--disable-component-update", "--disable-default-apps", "--disable-extensions",
            "--disable-domain-reliability", "--metrics-recording-only", "--mute-audio", "--no-pings",
            "--disable-features=NetworkTimeServiceQuerying", "--bwsi",
            "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
            f"--proxy-server=http://127.0.0.1:{proxy_port}", "--proxy-bypass-list=<-loopback>",
            "--hide-scrollbars", "--virtual-time-budget=10000", f"--user-data-dir={profile}",
            *extra, url]
    return subprocess.run(args, capture_output=True, text=True, timeout=timeout)
