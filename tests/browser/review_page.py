#!/usr/bin/env python3
"""Drives `bengal-hp review`'s page in headless Chromium (Selenium), on the mini fixture.

Usage: review_page.py BENGAL_HP_BINARY [--screenshot docs/figures/review.png]

Open the page, move a slider, use the keys (select an axis, nudge, save, exclude,
previous), reload and resume; then check the corrections file holds exactly those
rows, and compare the page's drawing of a head at its stored pose with
`bengal-hp show`'s overlay of the same head (the axis tips within a few pixels).
Only 127.0.0.1 is contacted. Exit 0 when every check passes.
"""
import csv
import io
import math
import os
import subprocess
import sys
import tempfile
import time

from PIL import Image
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support import expected_conditions as EC
from selenium.webdriver.support.ui import WebDriverWait

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MINI = os.path.join(ROOT, "fixtures", "mini")
TIP_TOLERANCE_PX = 4.0
FAILURES = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        FAILURES.append(what)


def start_server(binary, corrections, extra=()):
    proc = subprocess.Popen(
        [binary, "review", MINI, "--corrections", corrections, "--annotator", "tester",
         "--limit", "5", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    url = proc.stdout.readline().strip()
    if not url.startswith("http://127.0.0.1:"):
        proc.kill()
        sys.exit("review printed no URL: %r %s" % (url, proc.stderr.read()))
    return proc, url


def browser():
    opts = webdriver.ChromeOptions()
    opts.binary_location = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    profile = tempfile.mkdtemp(prefix="review-chromium-")
    for flag in ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 "--disable-dev-shm-usage", "--force-device-scale-factor=1",
                 "--window-size=1280,800", "--user-data-dir=" + profile]:
        opts.add_argument(flag)
    service = Service(os.environ.get("CHROMEDRIVER", "/usr/bin/chromedriver"))
    driver = webdriver.Chrome(service=service, options=opts)
    driver.set_window_size(1280, 800)
    return driver


def wait_ready(driver, pos=None, timeout=20):
    end = time.time() + timeout
    while time.time() < end:
        ready = driver.execute_script("return document.body.dataset.ready")
        at = driver.execute_script("return document.body.dataset.pos")
        if ready == "1" and (pos is None or at == str(pos)):
            return
        time.sleep(0.05)
    raise AssertionError("page not ready at position %s (at %s)" % (pos, at))


def st(driver, expr):
    return driver.execute_script("return window.bengalReview.state." + expr)


def keys(driver, *ks):
    ActionChains(driver).send_keys(*ks).perform()


def rows(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def axis_tip(img, origin, expected, color):
    """The farthest pixel of `color` along the ray from `origin` through `expected`,
    within 3 px of that line and up to 1.3 times its length: the drawn tip."""
    rgb = img.convert("RGB")
    w, h = rgb.size
    dx, dy = expected[0] - origin[0], expected[1] - origin[1]
    length = math.hypot(dx, dy)
    if length < 4:
        return None
    ux, uy = dx / length, dy / length
    best = None
    pix = rgb.load()
    steps = int(1.3 * length) + 1
    for s in range(steps):
        for off in range(-3, 4):
            x = round(origin[0] + ux * s - uy * off)
            y = round(origin[1] + uy * s + ux * off)
            if not (0 <= x < w and 0 <= y < h):
                continue
            if color(pix[x, y]):
                t = (x - origin[0]) * ux + (y - origin[1]) * uy
                if best is None or t > best[0]:
                    best = (t, (x, y))
    return best[1] if best else None


COLORS = {
    "x (red)": lambda p: p[0] > 170 and p[1] < 90 and p[2] < 90,
    "y (green)": lambda p: p[1] > 140 and p[0] < 90 and p[2] < 90,
    "z (blue)": lambda p: p[2] > 170 and p[0] < 90 and p[1] < 110,
}


def type_into(driver, field, text):
    el = driver.find_element(By.ID, field)
    el.click()
    el.send_keys(Keys.CONTROL, "a")
    el.send_keys(text)
    driver.execute_script("document.activeElement.blur()")


def exact_checks(driver, corrections, items, before):
    """Issue 34, items 1, 2 and 4, at head 4 (and 5): what is typed is saved exactly,
    an out-of-range value is refused visibly, an angle moved away and back is kept,
    and keys typed while a head loads are queued."""
    pos = st(driver, "pos")
    stored = st(driver, "item")["stored"]
    # 200 is refused visibly, never clamped: the save is refused and nothing written.
    type_into(driver, "num-roll", "200")
    cls = driver.find_element(By.ID, "num-roll").get_attribute("class")
    keys(driver, "s")
    time.sleep(0.4)
    msg = driver.find_element(By.ID, "message").text
    check("invalid" in cls and msg.startswith("NOT saved") and len(rows(corrections)) == before,
          "roll 200 is refused visibly (%r, %r) and nothing is saved" % (cls, msg))
    # 12.34 typed is 12.34 saved; roll back at its stored value by the keys.
    type_into(driver, "num-yaw", "12.34")
    type_into(driver, "num-roll", str(stored["roll"]))
    keys(driver, "3", Keys.ARROW_UP, Keys.ARROW_DOWN)
    check(st(driver, "cur")["roll"] == stored["roll"], "3 ↑ ↓ returns roll to its stored value exactly")
    keys(driver, "s")
    wait_ready(driver, pos + 1)
    got = rows(corrections)
    last = got[-1] if got else {}
    check(len(got) == before + 1 and last.get("status") == "corrected"
          and float(last["yaw"]) == 12.34 and float(last["roll"]) == stored["roll"]
          and float(last["pitch"]) == stored["pitch"],
          "typed 12.34 is saved as 12.34, the untouched angles bit-exact (%s)" % last)
    # Head 5 (the last): 2 ↑ ↓ s is kept with the stored values, not a 0.04° change.
    stored5 = st(driver, "item")["stored"]
    keys(driver, "2", Keys.ARROW_UP, Keys.ARROW_DOWN, "s")
    deadline = time.time() + 10
    while len(rows(corrections)) < before + 2 and time.time() < deadline:
        time.sleep(0.1)
    got = rows(corrections)
    last = got[-1] if got else {}
    check(last.get("status") == "kept" and float(last["yaw"]) == stored5["yaw"],
          "2 ↑ ↓ s saves kept with the stored yaw %r exactly (%s)" % (stored5["yaw"], last))
    # Keys typed while heads load are queued in order, none dropped: from the last
    # head, k four times lands on the first.
    keys(driver, "k", "k", "k", "k")
    deadline = time.time() + 10
    while st(driver, "pos") != 0 and time.time() < deadline:
        time.sleep(0.1)
    check(st(driver, "pos") == 0, "k k k k typed at once moves four heads back (at %s)" % st(driver, "pos"))


def row_of(corrections, image):
    return next((r for r in rows(corrections) if r["image"] == image), None)


def two_tabs_and_undo(driver, url, corrections):
    """Issue 34, item 5 and undo: two tabs on one head never overwrite each other
    silently, and `u` undoes a save (an exclude too) by restoring what was there."""
    a = driver.current_window_handle
    pos = st(driver, "pos")
    item = st(driver, "item")
    image, stored = item["image"], item["stored"]
    # Tab B decides the head: yaw + 5.
    driver.switch_to.new_window("tab")
    driver.get(url)
    wait_ready(driver)
    keys(driver, "G")
    WebDriverWait(driver, 5).until(EC.alert_is_present())
    al = driver.switch_to.alert
    al.send_keys(str(pos + 1))
    al.accept()
    wait_ready(driver, pos)
    keys(driver, "2")
    ActionChains(driver).key_down(Keys.SHIFT).send_keys(Keys.ARROW_UP).key_up(Keys.SHIFT).perform()
    keys(driver, "s")
    wait_ready(driver, pos + 1)
    theirs = row_of(corrections, image)
    b = driver.current_window_handle
    driver.switch_to.window(a)
    # Tab A, on the same head since before: yaw - 5, refused, both shown.
    keys(driver, "2")
    ActionChains(driver).key_down(Keys.SHIFT).send_keys(Keys.ARROW_DOWN).key_up(Keys.SHIFT).perform()
    keys(driver, "s")
    time.sleep(0.5)
    msg = driver.find_element(By.ID, "message").text
    check(st(driver, "pos") == pos and "another tab" in msg and row_of(corrections, image) == theirs
          and float(theirs["yaw"]) == stored["yaw"] + 5,
          "a save over another tab's decision is refused, showing both (%r)" % msg)
    # Saving again replaces it knowingly; u restores the other tab's decision.
    keys(driver, "s")
    wait_ready(driver, pos + 1)
    mine = row_of(corrections, image)
    check(float(mine["yaw"]) == stored["yaw"] - 5, "saving again replaces it (%s)" % mine)
    keys(driver, "u")
    deadline = time.time() + 10
    while row_of(corrections, image) != theirs and time.time() < deadline:
        time.sleep(0.1)
    back = row_of(corrections, image)
    check(back is not None and float(back["yaw"]) == stored["yaw"] + 5 and st(driver, "pos") == pos,
          "u undoes it: the other tab's yaw is back (%s)" % back)
    # An exclude, undone.
    keys(driver, "x")
    WebDriverWait(driver, 5).until(EC.alert_is_present())
    driver.switch_to.alert.accept()
    wait_ready(driver, pos + 1)
    check(row_of(corrections, image)["status"] == "excluded", "x excludes")
    keys(driver, "u")
    deadline = time.time() + 10
    while row_of(corrections, image)["status"] == "excluded" and time.time() < deadline:
        time.sleep(0.1)
    back = row_of(corrections, image)
    check(back["status"] == "corrected" and float(back["yaw"]) == stored["yaw"] + 5,
          "u undoes the exclude (%s)" % back)
    driver.switch_to.window(b)
    driver.close()
    driver.switch_to.window(a)


def main():
    binary = os.path.abspath(sys.argv[1])
    shot = None
    if "--screenshot" in sys.argv:
        shot = sys.argv[sys.argv.index("--screenshot") + 1]
    tmp = tempfile.mkdtemp(prefix="review-browser-")
    corrections = os.path.join(tmp, "c.csv")
    proc, url = start_server(binary, corrections)
    driver = browser()
    try:
        base = url.split("/?")[0]
        driver.get(base + "/")
        check("403" in driver.page_source, "the page without the token is refused (403)")
        driver.get(url)
        wait_ready(driver, 0)
        queue = st(driver, "queue")
        items = queue["items"]
        check(queue["total"] == 5 and queue["done"] == 0, "a fresh queue of 5 heads, none done")
        layout = driver.execute_script(
            "const b = document.getElementById('next').getBoundingClientRect();"
            "const c = document.getElementById('canvas').getBoundingClientRect();"
            "return [document.documentElement.scrollWidth, b.bottom, b.right, c.bottom, c.right,"
            " window.innerWidth, window.innerHeight]")
        check(layout[0] <= layout[5] and layout[1] <= layout[6] and layout[3] <= layout[6],
              "at 1280×800 the canvas and the buttons fit the window: %s" % layout)

        # The page's axis formula against the server's (overlay::axis_ends).
        item = st(driver, "item")
        ends = driver.execute_script(
            "const it = window.bengalReview.state.item;"
            "return window.bengalReview.axisEnds(it.stored, it.origin, it.length)")
        err = max(abs(a - b) for e, r in zip(ends, item["stored_ends"]) for a, b in zip(e, r))
        check(err < 1e-9, "the page's axis ends equal overlay::axis_ends (max diff %.2e px)" % err)

        # Move the yaw slider with the mouse.
        stored0 = item["stored"]
        slider = driver.find_element(By.ID, "slider-yaw")
        ActionChains(driver).click_and_hold(slider).move_by_offset(60, 0).release().perform()
        yaw = st(driver, "cur.yaw")
        shown = float(driver.find_element(By.ID, "num-yaw").get_attribute("value"))
        check(abs(yaw - stored0["yaw"]) > 0.5 and abs(shown - yaw) < 1e-9,
              "dragging the yaw slider changes yaw (%.1f → %.1f) and its number field" % (stored0["yaw"], yaw))
        # Keys: pitch +1 +1 +5, roll -1.
        driver.find_element(By.TAG_NAME, "body").click()
        keys(driver, "1", Keys.ARROW_UP, Keys.ARROW_UP)
        ActionChains(driver).key_down(Keys.SHIFT).send_keys(Keys.ARROW_UP).key_up(Keys.SHIFT).perform()
        keys(driver, "3", Keys.ARROW_DOWN)
        cur = st(driver, "cur")
        # Nudges are exact: the stored value ± whole degrees, never snapped to a grid.
        want_pitch = stored0["pitch"] + 7
        want_roll = stored0["roll"] - 1
        check(abs(cur["pitch"] - want_pitch) < 1e-9 and abs(cur["roll"] - want_roll) < 1e-9,
              "1 ↑ ↑ Shift+↑ and 3 ↓ nudge pitch by +7° and roll by −1° exactly (%s)" % cur)
        check(driver.find_element(By.ID, "unsaved").is_displayed(),
              "the unsaved-edit mark shows after an edit")
        # Leaving with unsaved edits asks; dismissing stays on the head, edits kept.
        keys(driver, "j")
        WebDriverWait(driver, 5).until(EC.alert_is_present())
        driver.switch_to.alert.dismiss()
        time.sleep(0.3)
        check(st(driver, "pos") == 0 and abs(st(driver, "cur")["pitch"] - want_pitch) < 1e-9,
              "j with unsaved edits asks, and dismissing keeps the head and its edits")
        keys(driver, "s")
        wait_ready(driver, 1)
        keys(driver, "s")  # unchanged: kept
        wait_ready(driver, 2)
        keys(driver, "x")  # asks first: dismissed, nothing saved
        WebDriverWait(driver, 5).until(EC.alert_is_present())
        driver.switch_to.alert.dismiss()
        time.sleep(0.3)
        check(st(driver, "pos") == 2 and len(rows(corrections)) == 2,
              "x asks before excluding, and a dismissed question excludes nothing")
        keys(driver, "x")  # excluded
        WebDriverWait(driver, 5).until(EC.alert_is_present())
        driver.switch_to.alert.accept()
        wait_ready(driver, 3)
        keys(driver, "k")
        wait_ready(driver, 2)
        decision = driver.find_element(By.ID, "decision").text
        check(decision.startswith("decided: excluded"), "previous (k) shows the excluded head's decision")

        # Reload: resumes at the first head not decided.
        driver.refresh()
        wait_ready(driver, 3)
        done = driver.find_element(By.ID, "done").text
        check(done == "3 done", "after a reload the page resumes at head 4 with 3 done (%r)" % done)

        got = rows(corrections)
        check(len(got) == 3, "the corrections file holds exactly 3 rows (%d)" % len(got))
        if len(got) == 3:
            r0, r1, r2 = got
            check(r0["image"] == items[0]["image"] and r0["status"] == "corrected"
                  and abs(float(r0["yaw"]) - yaw) < 1e-9
                  and abs(float(r0["pitch"]) - want_pitch) < 1e-9
                  and abs(float(r0["roll"]) - want_roll) < 1e-9
                  and r0["annotator"] == "tester" and r0["utc"].endswith("Z"),
                  "row 1: the first head corrected with the slider's yaw and the nudged pitch and roll")
            check(r1["image"] == items[1]["image"] and r1["status"] == "kept"
                  and abs(float(r1["yaw"]) - items[1]["stored"]["yaw"]) < 1e-9,
                  "row 2: the second head kept, with its stored angles")
            check(r2["image"] == items[2]["image"] and r2["status"] == "excluded",
                  "row 3: the third head excluded")

        # The drawing against show's overlay: head 4 at its stored pose, re-derived axis hidden.
        keys(driver, "d")
        item = st(driver, "item")
        canvas = driver.find_element(By.ID, "canvas")
        page = Image.open(io.BytesIO(canvas.screenshot_as_png))
        check(page.size == tuple(item["canvas"]), "the canvas screenshot is %s px (%s)" % (item["canvas"], page.size))
        show_png = os.path.join(tmp, "show.png")
        subprocess.run([binary, "show", MINI, item["image"], "--split", item["split"],
                        "--upscale", str(max(item["canvas"])), "--out", show_png, "--quiet"], check=True)
        drawn = Image.open(show_png)
        check(drawn.size == page.size, "show draws the head at the same size (%s)" % (drawn.size,))
        origin = item["origin"]
        for (name, color), exp in zip(COLORS.items(), item["stored_ends"]):
            if math.hypot(exp[0] - origin[0], exp[1] - origin[1]) < 4:
                print("skip %s: the axis is %.1f px long" % (name, math.hypot(exp[0] - origin[0], exp[1] - origin[1])))
                continue
            a, b = axis_tip(page, origin, exp, color), axis_tip(drawn, origin, exp, color)
            ok = a is not None and b is not None and math.dist(a, b) <= TIP_TOLERANCE_PX \
                and math.dist(a, exp) <= TIP_TOLERANCE_PX
            check(ok, "axis %s tip: page %s, show %s, expected (%.1f, %.1f)" % (name, a, b, exp[0], exp[1]))
        exact_checks(driver, corrections, items, len(rows(corrections)))
        # G goes to a head by number; the progress bar and the pose in words follow.
        keys(driver, "G")
        WebDriverWait(driver, 5).until(EC.alert_is_present())
        a = driver.switch_to.alert
        a.send_keys("3")
        a.accept()
        wait_ready(driver, 2)
        bar = driver.execute_script("const b = document.getElementById('progress'); return [b.value, b.max]")
        words = driver.find_element(By.ID, "pose-text").get_attribute("textContent")
        check(st(driver, "pos") == 2 and bar == [5, 5] and words.startswith("Pose drawn: pitch"),
              "G 3 shows head 3; the progress bar reads 5 of 5; the pose in words: %r" % words)
        # A phone-width window: the controls get the width, the canvas fits.
        driver.set_window_size(390, 844)
        time.sleep(0.3)
        w = driver.execute_script(
            "return [document.getElementById('controls').getBoundingClientRect().width,"
            " document.getElementById('canvas').getBoundingClientRect().width,"
            " document.documentElement.clientWidth]")
        check(w[0] > 250 and w[1] <= w[2], "at 390 px the controls are %.0f px wide and the canvas fits (%s)" % (w[0], w))
        driver.set_window_size(1280, 800)
        two_tabs_and_undo(driver, url, corrections)
        # Zoom: + twice magnifies 4×, 0 goes back; the drawing is the same at 1×.
        keys(driver, "+", "+")
        z = st(driver, "zoom")
        keys(driver, "0")
        check(z == 4 and st(driver, "zoom") == 1, "+ + zooms to 4×, 0 back to 1× (%s)" % z)
        if shot:
            # The re-derived axis back on, and yaw moved by 15° so that the edited
            # (solid) and re-derived (dashed) axes part.
            keys(driver, "d", "2")
            for _ in range(3):
                ActionChains(driver).key_down(Keys.SHIFT).send_keys(Keys.ARROW_UP).key_up(Keys.SHIFT).perform()
            driver.execute_script("document.activeElement.blur()")
            driver.save_screenshot(shot)
            print("wrote", shot)
    finally:
        driver.quit()
        proc.kill()
        proc.wait()
    # A second server on the same file is refused while one runs; after a kill -9 it starts.
    proc, _ = start_server(binary, corrections)
    second = subprocess.run([binary, "review", MINI, "--corrections", corrections],
                            capture_output=True, text=True, timeout=60)
    check(second.returncode != 0 and "another review" in second.stderr,
          "a second server on the same corrections file is refused")
    proc.kill()
    proc.wait()
    if FAILURES:
        print("%d check(s) failed" % len(FAILURES))
        return 1
    print("browser test passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
