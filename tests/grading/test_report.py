"""The junit and html formats of `shadepipe grade` on the worked example (examples/grading):
the JUnit file's structure (report_check.JUNIT, and api/schema/junit.xsd where python3-lxml
is installed), its failures and errors per student against expected.json, its attachments
as PNG files; the HTML report self-contained (nothing but data: and # in any src or href,
its Content-Security-Policy hashes those of its style and script), byte-identical on one
worker or two, every student's text escaped; and the report in headless Chromium with the
network off and every connection recorded: it loads with none, its script runs, every
image decodes, the DOM counts the images and verdicts of the grades, and a screenshot is a
real picture. The Chromium tests skip when it is not installed (scripts/install-deps.sh
installs it)."""

import base64
import hashlib
import html.parser
import json
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET

import pytest

import report_check
from conftest import EXAMPLE

ASSIGNMENT = json.loads((EXAMPLE / "assignment.json").read_text())
SCENES = [s["name"] for s in ASSIGNMENT["scenes"]]
PROGRAM_OF = {s["name"]: s.get("program") for s in ASSIGNMENT["scenes"]}
HOSTILE = 'x&y<img src=x onerror=alert(1)>"]]>\x1b'
HOSTILE_ERROR = '#error ]]> <script>alert(2)</script> & "q"\x01'


def grade(shadepipe_bin, submissions, out, *args):
    run = subprocess.run([shadepipe_bin, "grade", str(EXAMPLE / "assignment.json"),
                          str(submissions), "-o", str(out), "--timeout-ms", "2000", "-q", *args],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    return run


@pytest.fixture(scope="module")
def graded(tmp_path_factory, shadepipe_bin):
    out = tmp_path_factory.mktemp("report")
    grade(shadepipe_bin, EXAMPLE / "submissions", out, "--format", "json", "--format", "html",
          "--format", "junit")
    return out


@pytest.fixture(scope="module")
def junit(graded):
    return ET.parse(graded / "junit.xml").getroot()


@pytest.fixture(scope="module")
def hostile(tmp_path_factory, shadepipe_bin):
    """A class of two: `correct`, and a student whose folder name and compile error are made
    to break markup, whose gouraud.vert is missing (3 ungraded scenes)."""
    root = tmp_path_factory.mktemp("hostile")
    subs = root / "submissions"
    shutil.copytree(EXAMPLE / "submissions" / "correct", subs / "correct")
    bad = subs / HOSTILE
    shutil.copytree(EXAMPLE / "submissions" / "correct", bad)
    frag = (bad / "phong.frag").read_text().splitlines()
    frag.insert(1, HOSTILE_ERROR)
    (bad / "phong.frag").write_text("\n".join(frag) + "\n")
    (bad / "gouraud.vert").unlink()
    out = root / "out"
    grade(shadepipe_bin, subs, out, "--only", "correct", "--only", HOSTILE, "--format", "json",
          "--format", "html", "--format", "junit")
    return out


def verdicts(expected, student):
    return [expected[student].get(s, "pass") for s in SCENES]


class Tags(html.parser.HTMLParser):
    """Every start tag of a page with its attributes, and the text of <style> and <script>."""

    def __init__(self, text):
        super().__init__(convert_charrefs=True)
        self.tags, self.texts, self.data, self._in = [], {"style": "", "script": ""}, [], None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        self._in = tag if tag in self.texts else None

    def handle_endtag(self, tag):
        self._in = None

    def handle_data(self, data):
        if self._in:
            self.texts[self._in] += data
        self.data.append(data)

    def all(self, tag, **attrs):
        return [a for t, a in self.tags if t == tag and all(a.get(k) == v for k, v in attrs.items())]


# --- JUnit ---

def test_junit_has_the_documented_structure(junit):
    report_check.check_junit(junit)
    assert junit.get("name") == ASSIGNMENT["title"]
    assert [s.get("name") for s in junit] == sorted(s.get("name") for s in junit)
    for suite in junit:
        cases = suite.findall("testcase")
        assert [c.get("name") for c in cases] == SCENES
        for c in cases:
            assert c.get("classname") == \
                "phong-and-gouraud-shading-lecture-exercise." + suite.get("name")
        props = {p.get("name"): p.get("value") for p in suite.find("properties")}
        assert set(props) == {"score", "max_score", "gradable"}
        assert props["max_score"] == "10" and props["gradable"] == "true"


def test_junit_failures_are_the_verdicts_of_expected_json(junit, expected, graded):
    suites = {s.get("name"): s for s in junit}
    assert set(suites) == set(expected)
    for student, want in expected.items():
        got = []
        for c in suites[student].findall("testcase"):
            failure = c.find("failure")
            assert c.find("error") is None, (student, c.get("name"))
            out = c.find("system-out").text
            verdict = re.match(r"verdict: (\w+), ", out).group(1)
            got.append(verdict)
            if verdict in ("pass", "warn"):
                assert failure is None
            else:
                types = {"fail": "fail", "timeout": "timeout", "error": "shader_compile"}
                assert failure is not None and failure.get("type") == types[verdict]
                assert failure.get("message") and failure.text
        assert got == verdicts(expected, student), student
        result = json.loads((graded / student / "result.json").read_text())
        props = {p.get("name"): p.get("value") for p in suites[student].find("properties")}
        assert float(props["score"]) == result["score"]


def test_junit_attaches_the_images_as_png_files(junit, graded, expected):
    for suite in junit:
        for c in suite.findall("testcase"):
            lines = c.find("system-out").text.splitlines()
            files = [m.group(1) for m in map(re.compile(r"^\[\[ATTACHMENT\|(.+)\]\]$").match, lines) if m]
            assert all("ATTACHMENT" not in l or re.match(r"^\[\[ATTACHMENT\|.+\]\]$", l) for l in lines)
            verdict = expected[suite.get("name")].get(c.get("name"), "pass")
            if verdict in ("error", "timeout"):
                assert files == []
                continue
            base = f"{graded}/{suite.get('name')}/{c.get('name')}"
            # The heatmap first: GitLab shows only a test case's first attachment.
            assert files == [base + ".diff.png", base + ".png", base + ".reference.png"]
            for f in files:
                with open(f, "rb") as png:
                    assert png.read(8) == b"\x89PNG\r\n\x1a\n", f


def test_junit_failure_texts_carry_the_diagnostics(junit):
    suites = {s.get("name"): s for s in junit}
    case = {c.get("name"): c for c in suites["compile_error"].findall("testcase")}["phong_front"]
    failure = case.find("failure")
    assert failure.get("message").startswith("the fragment shader does not compile: line 35:2")
    line35 = (EXAMPLE / "submissions" / "compile_error" / "phong.frag").read_text().splitlines()[34]
    assert "phong.frag:35:2: error: syntax error" in failure.text
    assert f"   35 | {line35}\n" in failure.text
    rim = {c.get("name"): c for c in suites["no_nl_gate"].findall("testcase")}["phong_rim"]
    assert re.match(r"^max 2\d\d/255, [0-9.]+% of the pixels over the fail tolerance",
                    rim.find("failure").get("message"))
    assert "N.L" in rim.find("system-out").text
    loop = {c.get("name"): c for c in suites["endless_loop"].findall("testcase")}["phong_rim"]
    assert loop.find("failure").get("type") == "timeout"


def test_junit_validates_against_the_xsd(graded, hostile):
    etree = pytest.importorskip("lxml.etree", reason="python3-lxml is not installed")
    schema = etree.XMLSchema(etree.parse(str(EXAMPLE.parents[1] / "api" / "schema" / "junit.xsd")))
    for f in (graded / "junit.xml", hostile / "junit.xml"):
        doc = etree.parse(str(f))
        assert schema.validate(doc), schema.error_log


def test_junit_escapes_what_students_write(hostile):
    text = (hostile / "junit.xml").read_text()
    root = ET.fromstring(text)  # it parses at all: nothing ended an attribute or a CDATA
    report_check.check_junit(root)
    name = HOSTILE.replace("\x1b", "\ufffd")
    suites = {s.get("name"): s for s in root}
    assert set(suites) == {"correct", name}
    cases = {c.get("name"): c for c in suites[name].findall("testcase")}
    assert cases["phong_front"].get("classname").endswith("." + name)
    failure = cases["phong_front"].find("failure")
    assert failure.get("type") == "shader_compile"
    assert ']]> <script>alert(2)</script> & "q"\ufffd' in failure.text
    # The missing gouraud.vert: an <error>, not the student's result.
    errors = [n for n in SCENES if cases[n].find("error") is not None]
    assert errors == [n for n in SCENES if PROGRAM_OF[n] == "gouraud"]
    for n in errors:
        e = cases[n].find("error")
        assert e.get("type") == "ungraded" and "gouraud.vert" in e.get("message")
    assert suites[name].get("errors") == "3" and suites[name].get("failures") == "4"
    assert "\x1b" not in text and "\x01" not in text


# --- HTML, statically ---

def test_html_is_self_contained(graded):
    text = (graded / "report.html").read_text()
    page = Tags(text)
    for tag, attrs in page.tags:
        assert tag not in ("link", "iframe", "object", "embed", "base", "form", "frame"), tag
        for k in ("src", "href", "srcset", "action", "poster", "data"):
            if k in attrs:
                assert attrs[k].startswith("data:image/png;base64,") or attrs[k].startswith("#"), (tag, k)
    assert "url(" not in page.texts["style"] and "@import" not in page.texts["style"]
    assert not re.search(r"fetch|XMLHttpRequest|import\(|src\s*=|WebSocket", page.texts["script"])
    (csp,) = page.all("meta", **{"http-equiv": "Content-Security-Policy"})
    policy = dict(p.strip().split(" ", 1) for p in csp["content"].split(";"))
    assert policy["default-src"] == "'none'" and policy["img-src"] == "data:"
    for kind in ("style", "script"):
        digest = base64.b64encode(hashlib.sha256(page.texts[kind].encode()).digest()).decode()
        assert policy[f"{kind}-src"] == f"'sha256-{digest}'", \
            f"grade_html.cpp: k{kind.title()}Hash must be sha256-{digest}"


def test_html_counts_the_images_and_verdicts_of_the_grades(graded, expected):
    page = Tags((graded / "report.html").read_text())
    with_images = 0
    for student in expected:
        result = json.loads((graded / student / "result.json").read_text())
        with_images += sum("image" in s for s in result["scenes"])
    imgs = page.all("img")
    assert len(imgs) == 3 * with_images
    for kind in ("reference", "candidate", "heatmap"):
        assert len(page.all("img", **{"data-kind": kind})) == with_images
    for img in imgs:
        png = base64.b64decode(img["src"].split(",", 1)[1])
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and img["width"] == "256"
    cells = [a for a in page.all("td") if "verdict" in a.get("class", "").split()]
    assert len(cells) == len(expected) * len(SCENES)
    for student in expected:
        got = [a["class"] for a in cells if a["data-student"] == student]
        assert got == [f"verdict verdict-{v}" for v in verdicts(expected, student)]
        assert [a["data-scene"] for a in cells if a["data-student"] == student] == SCENES


def test_html_shows_compile_errors_on_the_students_lines(graded):
    text = (graded / "report.html").read_text()
    section = text[text.index('<section class="student" id="st-0" data-student="compile_error"'):]
    section = section[:section.index("</section>")]
    listing = re.search(r'<pre class="source">(.*?)</pre>', section, re.S).group(1)
    source = (EXAMPLE / "submissions" / "compile_error" / "phong.frag").read_text().splitlines()
    marked = re.findall(r'<span class="line err" data-line="(\d+)">', listing)
    assert marked == ["35"]
    assert len(re.findall(r'<span class="line[^"]*" data-line=', listing)) == len(source)
    after = listing[listing.index('data-line="35"'):]
    assert re.match(r'data-line="35"><span class="ln">35</span>[^\n]*</span>\n'
                    r'<span class="diag">error \(line 35, column 2\): syntax error', after)
    assert 'href="#st-0-err-0">on the source</a>' in section
    assert "Hint: " in section


def test_html_escapes_what_students_write(hostile):
    text = (hostile / "report.html").read_text()
    page = Tags(text)
    assert len(page.all("script")) == 1
    assert not any(k.startswith("on") for _, a in page.tags for k in a)
    assert all(a.get("data-kind") for a in page.all("img"))
    name = HOSTILE.replace("\x1b", "\ufffd")
    assert len(page.all("section", **{"data-student": name})) == 1
    words = "".join(page.data)
    assert ']]> <script>alert(2)</script> & "q"\ufffd' in words
    assert name in words
    cells = [a for a in page.all("td") if a.get("data-student") == name]
    assert [a["class"] for a in cells] == \
        ["verdict verdict-error" if PROGRAM_OF[n] == "phong" else "verdict verdict-ungraded"
         for n in SCENES]
    assert "\x1b" not in text and "\x01" not in text


def test_html_and_junit_are_the_same_on_one_worker_and_two(graded, tmp_path, shadepipe_bin):
    """Graded again with --jobs 1: report.html byte for byte, junit.xml but for its
    documented varying field (the time attributes) and the -o folder in the paths."""
    grade(shadepipe_bin, EXAMPLE / "submissions", tmp_path, "--jobs", "1", "--format", "html",
          "--format", "junit")
    assert (tmp_path / "report.html").read_bytes() == (graded / "report.html").read_bytes()

    def without_times(path, out):
        text = path.read_text().replace(str(out), "OUT")
        return re.sub(r' time="[0-9.]+"', "", text)

    assert without_times(tmp_path / "junit.xml", tmp_path) == \
        without_times(graded / "junit.xml", graded)


# --- HTML in headless Chromium ---

needs_chromium = pytest.mark.skipif(report_check.chromium() is None,
                                    reason="chromium is not installed (scripts/install-deps.sh)")


@pytest.fixture
def proxy():
    log = report_check.ConnectionLog()
    yield log
    log.close()


@needs_chromium
def test_chromium_setup_would_see_a_request(tmp_path, proxy):
    """The control: a page that does load something from elsewhere is seen by the proxy,
    so the tests below that see nothing mean nothing was asked for."""
    page = tmp_path / "leak.html"
    page.write_text('<!DOCTYPE html><html><body><img src="http://example.com/x.png"></body></html>')
    run = report_check.run_chromium(page.as_uri(), proxy.port, tmp_path / "profile", "--dump-dom")
    assert run.returncode == 0, run.stderr[-2000:]
    assert [r.split(" ")[1] for r in proxy.page_requests()] == ["http://example.com/x.png"], proxy.requests


@needs_chromium
def test_chromium_renders_the_report_with_no_request(graded, expected, tmp_path, proxy):
    url = (graded / "report.html").as_uri() + "#sort=score-desc"
    run = report_check.run_chromium(url, proxy.port, tmp_path / "profile", "--dump-dom")
    assert run.returncode == 0, run.stderr[-2000:]
    assert proxy.page_requests() == [], proxy.requests
    page = Tags(run.stdout)
    (body,) = page.all("body")
    assert body.get("data-ready") == "true"  # the script ran under the page's CSP
    with_images = sum(1 for s in expected for v in verdicts(expected, s) if v not in ("error", "timeout"))
    assert body.get("data-images") == str(3 * with_images)  # every data: URL decoded
    assert len(page.all("img")) == 3 * with_images
    for v in ("pass", "fail", "error", "timeout"):
        want = sum(verdicts(expected, s).count(v) for s in expected)
        assert len([a for a in page.all("td") if a.get("class") == f"verdict verdict-{v}"]) == want, v
    # Sorted by the script (#sort=score-desc): score descending, then by name.
    rows = [(float(a["data-score"]), a["data-student"]) for a in page.all("tr") if "data-score" in a]
    assert rows == sorted(rows, key=lambda r: (-r[0], r[1]))
    assert rows[0][1] == "correct"
    (head,) = page.all("th", **{"data-sort": "score"})
    assert head.get("aria-sort") == "descending"


@needs_chromium
def test_chromium_screenshot_is_a_picture(graded, tmp_path, proxy):
    shot = tmp_path / "shot.png"
    run = report_check.run_chromium((graded / "report.html").as_uri(), proxy.port,
                                    tmp_path / "profile", f"--screenshot={shot}",
                                    "--window-size=1000,700")
    assert run.returncode == 0, run.stderr[-2000:]
    assert proxy.page_requests() == [], proxy.requests
    width, height, rows = report_check.png_pixels(shot.read_bytes())
    assert (width, height) == (1000, 700)
    colours = {p for row in rows[::4] for p in row[::4]}
    assert len(colours) > 20  # text, the verdict colours, antialiasing: not a blank page
    # The overview's verdict colours are on it (pass green, fail red).
    assert (0xd8, 0xf3, 0xdc, 255) in colours and (0xff, 0xc9, 0xc9, 255) in colours
