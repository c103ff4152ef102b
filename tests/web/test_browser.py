"""End to end in a real browser: Debian's Chromium driven by Playwright (never a downloaded one).

The page is served by uvicorn on a free loopback port; the test types a sentence, clicks Speak
and watches the face canvas and the syllable strip while the page plays the utterance.
A screenshot goes to ``out/web-e2e.png``.
"""

from __future__ import annotations

import os
import socket
import threading
import time
from pathlib import Path

import pytest

CHROMIUM = Path("/usr/bin/chromium")
ROOT = Path(__file__).resolve().parents[2]
FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
    "--autoplay-policy=no-user-gesture-required",
]
SENTENCE = "你好，欢迎学习普通话。"

pytestmark = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.skipif(not CHROMIUM.exists(), reason="Debian chromium is not installed"),
]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def server(tmp_path, request):
    import uvicorn

    from ttvs.web import create_app

    port = _free_port()
    app = create_app(cache_dir=tmp_path / "cache", **getattr(request, "param", {}))
    config = uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning", lifespan="on")
    srv = uvicorn.Server(config)
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    for _ in range(200):  # bounded wait for start-up
        if srv.started:
            break
        time.sleep(0.05)
    assert srv.started, "uvicorn did not start"
    yield f"http://127.0.0.1:{port}"
    srv.should_exit = True
    th.join(timeout=10)


@pytest.fixture
def page(tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api")
    with sync_api.sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(
            str(tmp_path / "profile"),
            executable_path=str(CHROMIUM),
            headless=True,
            args=FLAGS,
            viewport={"width": 1100, "height": 1300},
        )
        try:
            pg = ctx.new_page()
            throttle = float(os.environ.get("TTVS_BROWSER_THROTTLE", "0"))
            if throttle > 1:  # reproduce a loaded machine: the page's CPU this many times slower
                ctx.new_cdp_session(pg).send("Emulation.setCPUThrottlingRate", {"rate": throttle})
            errors: list[str] = []
            pg.on("pageerror", lambda e: errors.append(str(e)))
            pg.errors = errors
            # The page's CSP refuses eval, which Playwright uses for a predicate given as an
            # expression: pass expressions as functions (evaluated by the debugger protocol).
            wait = pg.wait_for_function

            def wait_for_function(expr: str, **kw):
                if not expr.lstrip().startswith(("(", "async ", "function")):
                    expr = f"() => ({expr})"
                return wait(expr, **kw)

            pg.wait_for_function = wait_for_function
            # anything the Content-Security-Policy blocks is reported here
            pg.csp_violations = []
            pg.on(
                "console",
                lambda m: "Content Security Policy" in m.text and pg.csp_violations.append(m.text),
            )
            yield pg
        finally:
            ctx.close()


# Waits for the playback to start, then samples the mouth region and the highlighted syllable on
# every frame the page draws while it plays (at least 4 samples). Run it through
# ``speak_and_watch`` (armed before the click): evaluated after the playback started, it used to
# miss most of a short utterance on a loaded machine (the page's clock is the wall clock), and a
# sample every 60 ms of a timer saw fewer frames than the page drew.
_WATCH = """async () => {
  const st = window.ttvs, cv = document.getElementById('face');
  const ctx = cv.getContext('2d');
  const w0 = performance.now();
  while (!st.playing && !st.error && performance.now() - w0 < 180000) {
    await new Promise(r => setTimeout(r, 4));
  }
  const [x, y, w, h] = st.mouthRect.map(Math.round);
  const out = {sums: [], syl: [], clock: [], t: []};
  const t0 = performance.now();
  while (performance.now() - t0 < 60000) {
    await new Promise(r => requestAnimationFrame(r));
    const d = ctx.getImageData(x, y, w, h).data;
    let s = 0;
    for (let i = 0; i < d.length; i += 4) s += d[i] + d[i + 1] + d[i + 2];
    out.sums.push(s / (w * h));
    out.syl.push(st.currentSyllable);
    out.clock.push(st.clock.mode);
    out.t.push(st.t || 0);
    if (!st.playing && out.sums.length > 3) break;
  }
  out.error = st.error;
  out.frames = st.frameCount;
  return out;
}"""


def speak_and_watch(page, button: str = "#speak") -> dict:
    """Click ``button`` with the watcher already waiting in the page; its observations."""
    page.evaluate(f"() => {{ window.__watch = ({_WATCH})(); }}")
    page.click(button)
    return page.evaluate("() => window.__watch")


def test_page_speaks_in_the_browser(server, page):
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    assert page.evaluate("window.ttvs.error") is None
    engines = page.eval_on_selector_all("#engine option", "els => els.map(e => e.value)")
    assert "silent" in engines
    page.fill("#text", SENTENCE)
    obs = speak_and_watch(page)
    assert obs["error"] is None
    # the mouth region changes during playback (several distinct pictures, a real difference)
    sums = obs["sums"]
    assert len({round(s, 1) for s in sums}) >= 3, sums
    assert max(sums) - min(sums) > 2.0, sums
    # the current-syllable highlight moves forward through several syllables
    seen = [i for i in obs["syl"] if i >= 0]
    assert len(set(seen)) >= 3, obs["syl"]
    firsts = [seen[k] for k in range(len(seen)) if k == 0 or seen[k] != seen[k - 1]]
    assert firsts == sorted(firsts), firsts
    assert obs["t"][-1] > obs["t"][0]
    assert page.locator(".syl").count() == page.evaluate("window.ttvs.syllables.length")
    assert page.locator(".syl.current").count() <= 1
    # the download links point at result files under generated ids
    href = page.get_attribute("#dl-fap", "href")
    assert href and href.startswith("/api/v1/results/") and ".fap" in href
    # a still at the widest opening, for a person to look at
    page.evaluate("window.ttvs.seek(window.ttvs.widestOpen())")
    out = ROOT / "out"
    out.mkdir(exist_ok=True)
    page.screenshot(path=str(out / "web-e2e.png"), full_page=True)
    assert (out / "web-e2e.png").stat().st_size > 10_000
    assert page.locator(".syl.current").count() == 1
    assert not page.errors, page.errors


def test_page_reports_errors_and_keeps_working(server, page):
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready", timeout=30000)
    page.fill("#text", "hello")  # no Chinese: the server answers 422
    page.select_option("#engine", "silent")
    page.click("#speak")
    page.wait_for_function("window.ttvs.error", timeout=30000)
    assert "Chinese" in page.text_content("#status") or "chinese" in page.text_content("#status")
    page.fill("#text", "你好")
    page.click("#speak")
    page.wait_for_function(
        "window.ttvs.result && window.ttvs.syllables.length === 2", timeout=30000
    )
    assert not page.errors, page.errors


LONG = (
    "今天天气很好，我们一起去公园散步吧。公园里有很多花，红的黄的白的都有。"
    "小朋友们在草地上玩游戏，老人们在树下下棋。我们走累了就坐在湖边休息一会儿，"
    "看看水里的小鱼游来游去。傍晚的时候，太阳慢慢落山了，我们高高兴兴地回家了。"
    "第二天早上，我们又去图书馆看书。"
)


def test_long_text_streams_sentence_by_sentence(server, page):
    assert len(LONG) > 120  # the page streams texts over 120 characters
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready", timeout=30000)
    page.select_option("#engine", "silent")
    page.fill("#text", LONG)
    page.click("#speak")
    page.wait_for_function("window.ttvs.streamDone && !window.ttvs.error", timeout=60000)
    n_chunks = page.evaluate("window.ttvs.chunks.length")
    assert n_chunks == LONG.count("。")
    n_syl = page.evaluate("window.ttvs.syllables.length")
    assert page.locator(".syl").count() == n_syl > 60
    # chunks are laid end to end on one time line
    gaps = page.evaluate("""window.ttvs.chunks.slice(1).map((c, i) =>
        c.offset - (window.ttvs.chunks[i].offset + window.ttvs.chunks[i].duration))""")
    assert all(abs(g) < 1e-6 for g in gaps), gaps
    # play across the first boundary: the highlight moves into the second sentence. The
    # page's clock (performance.now, requestAnimationFrame, timers) is Playwright's fake one,
    # paused and advanced 20 ms at a time, so a loaded machine cannot skip a syllable.
    page.clock.install()
    page.clock.pause_at(time.time() * 1000 + 5000)  # from here time moves only by run_for
    page.evaluate("document.querySelectorAll('.syl')[0].click()")  # plays from a syllable
    page.clock.run_for(200)
    target = page.evaluate("window.ttvs.chunks[1].syllables[0].index")
    page.evaluate(f"document.querySelectorAll('.syl')[{target - 1}].click()")
    seen = []
    for _ in range(125):  # 2.5 s of the page's time
        page.clock.run_for(20)
        cur = page.evaluate("window.ttvs.currentSyllable")
        if cur >= 0:
            seen.append(page.evaluate(f"window.ttvs.syllables[{cur}].chunk"))
    assert 0 in seen and 1 in seen and seen == sorted(seen), seen
    assert not page.errors, page.errors


@pytest.fixture
def stub_fitter(monkeypatch):
    """The [fit] extra is optional: fitting returns the default face (the page's wiring is
    what is tested here; tests/face tests the fitter)."""
    from ttvs import pipeline

    def fit(photo, output, **kw):
        Path(output).write_text("{}")
        return pipeline.load_face(None)

    monkeypatch.setattr(pipeline, "fit_face", fit)


@pytest.mark.parametrize("server", [{"fit_available": True}], indirect=True)
def test_upload_a_photo_from_the_page(stub_fitter, server, page, tmp_path):
    import cv2
    import numpy as np

    photo = tmp_path / "me.png"
    cv2.imwrite(str(photo), np.full((64, 48, 3), 150, np.uint8))
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    assert page.is_visible("#photo")
    page.set_input_files("#photo", str(photo))
    page.wait_for_function(
        "window.ttvs.face && window.ttvs.face.id !== 'default' || window.ttvs.error", timeout=30000
    )
    assert page.evaluate("window.ttvs.error") is None
    face_id = page.evaluate("window.ttvs.face.id")
    assert len(face_id) == 24
    page.select_option("#engine", "silent")
    page.fill("#text", "你好")
    page.click("#speak")
    page.wait_for_function("window.ttvs.chunks.length === 1", timeout=30000)
    href = page.get_attribute("#dl-mp4", "href")
    assert f"face_id={face_id}" in href and "download=true" in href
    assert not page.errors, page.errors


def test_page_clock_falls_back_when_audio_cannot_play(server, page):
    # as in a browser that refuses autoplay or has no audio device
    page.add_init_script(
        "HTMLMediaElement.prototype.play = function () {"
        " return Promise.reject(new DOMException('no audio', 'NotAllowedError'));"
        " };"
    )
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    page.select_option("#engine", "fastspeech2")
    # a quarter speed: on a loaded machine the page draws a frame every few hundred ms of its
    # wall clock, and at 0.5x this utterance was over in a handful of frames
    page.select_option("#speed", "0.25")
    page.fill("#text", "你好，世界。")
    obs = speak_and_watch(page)
    assert obs["error"] is None
    assert set(obs["clock"]) == {"timer"}
    assert page.evaluate("document.getElementById('audio').playbackRate") == 0.25
    assert "timed by the page" in page.text_content("#clock-note")
    seen = [i for i in obs["syl"] if i >= 0]
    assert len(set(seen)) >= 3 and seen == sorted(seen), obs["syl"]
    assert len({round(s, 1) for s in obs["sums"]}) >= 3
    assert not page.errors, page.errors


def test_blink_slides_the_lid_over_the_eye_in_the_browser(server, page):
    """The page warps the same mesh: at the blink peak the upper lid's skin covers the iris (blue
    eyes of the default face: bluer than red at rest, redder than blue under the lid)."""
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    blueness = """() => {
      const st = window.ttvs, f = st.face, out = [];
      const ctx = document.getElementById('face').getContext('2d');
      for (const label of ['3.5', '3.6']) {
        const i = f.fp[label];
        // canvas px = photo px * scale + (ox, oy) (the framing's square fills the canvas)
        const x = Math.round(f.neutral[2 * i] * st.scale + (st.ox || 0));
        const y = Math.round(f.neutral[2 * i + 1] * st.scale + (st.oy || 0));
        const d = ctx.getImageData(x - 2, y - 2, 5, 5).data;
        let b = 0;
        for (let k = 0; k < d.length; k += 4) b += d[k + 2] - d[k];
        out.push(b / 25);
      }
      return out;
    }"""
    rest = page.evaluate(blueness)
    page.select_option("#engine", "silent")
    page.fill("#text", SENTENCE)
    page.click("#speak")
    page.wait_for_function("window.ttvs.chunks.length > 0 || window.ttvs.error", timeout=60000)
    assert page.evaluate("window.ttvs.error") is None
    # Every frame of the first chunk at the blink peak (upper lids 0.92 x 1024, lower 0.08 x 1024).
    ok = page.evaluate("""() => {
      const st = window.ttvs, tr = st.chunks[0].track;
      const cols = [19, 20, 21, 22].map((f) => tr.colOf[f]);
      if (cols.some((c) => c < 0)) return false;
      const peak = [942, 942, 82, 82];
      for (let r = 0; r < tr.n; r++) cols.forEach((c, j) => { tr.data[r * tr.k + c] = peak[j]; });
      st.seek(0.05);
      return true;
    }""")
    assert ok, "the track has no eyelid FAPs"
    peak = page.evaluate(blueness)
    (ROOT / "out").mkdir(exist_ok=True)
    page.screenshot(path=str(ROOT / "out" / "web-blink.png"))
    assert all(b > 5 for b in rest), rest
    assert all(b < -10 for b in peak), (rest, peak)
    assert not page.errors, page.errors


def test_page_works_under_its_content_security_policy(server, page):
    resp = page.goto(server + "/")
    csp = resp.headers["content-security-policy"]
    assert "script-src 'self'" in csp and "frame-ancestors 'none'" in csp
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    # the neural voice: its audio is played from a blob: URL
    # a sentence at a quarter speed, so that a loaded machine still draws it in many frames
    # (你好。 at 1x was over in two or three)
    page.fill("#text", SENTENCE)
    page.select_option("#speed", "0.25")
    obs = speak_and_watch(page)
    assert obs["error"] is None and len({round(s, 1) for s in obs["sums"]}) >= 3
    # a streamed text, and the offline API reader
    page.select_option("#engine", "silent")
    page.fill("#text", LONG)
    page.click("#speak")
    page.wait_for_function("window.ttvs.streamDone && !window.ttvs.error", timeout=60000)
    page.goto(server + "/docs")
    page.wait_for_function("document.body.innerText.includes('/api/v1/speak')", timeout=30000)
    assert not page.csp_violations, page.csp_violations
    assert not page.errors, page.errors
    # and the policy is enforced: an inline script is refused
    page.goto(server + "/")
    # the violation's console message comes after the evaluate's answer: wait for it (it was
    # looked for at once, and missed on a loaded machine)
    with page.expect_console_message(lambda m: "Content Security Policy" in m.text, timeout=30000):
        page.evaluate(
            """() => { const s = document.createElement('script');
                       s.textContent = 'window.inlineRan = true'; document.body.appendChild(s); }"""
        )
    assert page.evaluate("window.inlineRan") is None
    assert page.csp_violations


def test_current_syllable_stays_visible_in_the_strip_on_a_phone(server, page):
    # A short text (one chunk) whose syllables overflow the 240 px strip on a narrow screen: the
    # highlighted syllable used to stay hidden below the strip's fold (QA, issue 8).
    page.set_viewport_size({"width": 390, "height": 844})
    warnings = []  # Chromium says it once per page, on the first slow readbacks
    page.on("console", lambda m: "willReadFrequently" in m.text and warnings.append(m.text))
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    page.select_option("#engine", "silent")
    page.fill("#text", "今天天气很好，我们一起去公园散步吧。妈妈买了苹果和面包。")
    page.click("#speak")
    page.wait_for_function("window.ttvs.result && window.ttvs.syllables.length > 20", timeout=60000)
    assert page.evaluate("window.ttvs.chunks.length") == 1
    box = page.locator("#syllables")
    assert page.evaluate(
        "(() => { const b = document.getElementById('syllables');"
        " return b.scrollHeight > b.clientHeight; })()"
    )
    scroll_y = page.evaluate("window.scrollY")
    last = page.evaluate(
        "(() => { const s = window.ttvs.syllables; const x = s[s.length - 1];"
        " return (x.start_s + x.end_s) / 2; })()"
    )
    page.evaluate(f"window.ttvs.seek({last})")
    cur = page.locator(".syl.current")
    assert cur.count() == 1
    b, r = box.bounding_box(), cur.bounding_box()
    assert b["y"] - 1 <= r["y"] and r["y"] + r["height"] <= b["y"] + b["height"] + 1, (b, r)
    # only the strip scrolled, not the page
    assert page.evaluate("window.scrollY") == scroll_y
    # a whole playback reads the face canvas back every frame without Chromium's
    # "willReadFrequently" performance warning (the face context asks for a CPU canvas)
    page.click("#replay")
    page.wait_for_function("window.ttvs.playing", timeout=30000)
    page.wait_for_function("!window.ttvs.playing", timeout=60000)
    assert not warnings, warnings
    assert not page.errors, page.errors


_TEXT_LINES = """(sel) => {
  // the number of lines the element's own text takes (one client rect per line box fragment)
  const el = document.querySelector(sel), r = document.createRange();
  const node = [...el.childNodes].find((n) => n.nodeType === 3 && n.textContent.trim());
  r.selectNodeContents(node);
  return new Set([...r.getClientRects()].map((q) => Math.round(q.top))).size;
}"""


def test_labels_do_not_wrap_word_by_word_on_a_phone(server, page):
    # On a 390 px phone the recording's label used to be squeezed beside its file input into a
    # column one word wide (7 lines), and the header's "API docs" link broke in two (QA).
    page.set_viewport_size({"width": 390, "height": 844})
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    assert page.evaluate(_TEXT_LINES, "#recording-row label") <= 2
    assert page.evaluate(_TEXT_LINES, "header nav a") == 1
    # the file input stays inside the page's width (nothing scrolls sideways)
    assert page.evaluate("document.documentElement.scrollWidth") <= 390
    box = page.locator("#recording").bounding_box()
    assert box["x"] + box["width"] <= 390
    assert not page.errors, page.errors


def test_page_timer_starts_at_the_first_drawn_frame(server, page):
    # Without audio the page's timer clock started when Speak's answer arrived; on a loaded
    # machine the page then took seconds to lay out and draw its first frame, and the animation
    # began seconds into the utterance (QA: the flaky clock and CSP tests saw the end only).
    # A stall of 1.5 s before the first frame is simulated in requestAnimationFrame.
    page.add_init_script(
        """(() => {
          const raf = window.requestAnimationFrame.bind(window);
          window.__stallMs = 0;
          window.requestAnimationFrame = (cb) => raf((ts) => {
            if (window.__stallMs && window.ttvs && window.ttvs.playing) {
              const end = performance.now() + window.__stallMs;
              window.__stallMs = 0;
              while (performance.now() < end) {}
            }
            cb(ts);
          });
        })()"""
    )
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    page.select_option("#engine", "silent")
    page.fill("#text", SENTENCE)
    page.evaluate(
        """() => { window.__first = (async () => {
          const st = window.ttvs, n0 = st.frameCount;
          window.__stallMs = 1500;  // in the first animation frame once it plays
          while (st.frameCount === n0) await new Promise((r) => setTimeout(r, 2));
          const t1 = st.t, p1 = performance.now();
          while (st.frameCount < n0 + 2) await new Promise((r) => setTimeout(r, 2));
          return [t1, st.t, (performance.now() - p1) / 1000];
        })(); }"""
    )
    page.click("#speak")
    first, second, wall_s = page.evaluate("() => window.__first")
    assert first < 0.1, first  # the first frame shows the start (was 1.5 s in)
    assert second <= first + wall_s + 0.05, (first, second, wall_s)  # then it runs on time
    assert not page.errors, page.errors


def _speak_silently(server, page, text: str) -> None:
    """Open the page, wait for its face, and speak ``text`` with the silent engine."""
    page.goto(server + "/")
    page.wait_for_function("window.ttvs && window.ttvs.ready && window.ttvs.face", timeout=30000)
    page.select_option("#engine", "silent")
    page.fill("#text", text)
    page.click("#speak")


def test_mp4_download_follows_the_view(server, page):
    # the MP4 link was the face alone whatever the page showed (QA)
    _speak_silently(server, page, "你好")
    page.wait_for_function("window.ttvs.chunks.length === 1", timeout=60000)
    assert "view=" not in page.get_attribute("#dl-mp4", "href")
    page.select_option("#view", "both")
    assert "view=both" in page.get_attribute("#dl-mp4", "href")
    page.select_option("#view", "side")
    href = page.get_attribute("#dl-mp4", "href")
    assert "view=side" in href and "download=true" in href
    page.select_option("#view", "front")
    assert "view=" not in page.get_attribute("#dl-mp4", "href")
    assert not page.errors, page.errors


def test_paper_mode_from_the_page(server, page):
    # the page had no way to ask for --paper, which the API and every command have (QA)
    _speak_silently(server, page, "不怕")
    page.wait_for_function("window.ttvs.result && !window.ttvs.playing", timeout=60000)
    assert page.evaluate("window.ttvs.result.params.paper") is False
    improved = page.evaluate("window.ttvs.result.params.lead_ms")
    page.check("#paper")
    page.click("#speak")
    page.wait_for_function("window.ttvs.result && window.ttvs.result.params.paper", timeout=60000)
    params = page.evaluate("window.ttvs.result.params")
    assert improved > 0 and params["lead_ms"] == 0 and params["still"] is True
    assert not page.errors, page.errors
