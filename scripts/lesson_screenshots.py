#!/usr/bin/env python3
"""Screenshots of every lesson in the window, for docs/lessons.md.

Usage: scripts/lesson_screenshots.py [--armlab build/release/app/armlab] [--out docs]
                                     [--only NAME ...]

For each lesson (a)..(f): a private Xvfb (1280x800), `armlab gui` with a fresh settings
folder, a click on Lessons > the lesson (xdotool, the real input path, at the rectangles of
--ui-map), a wait until its B run is 90 % through (or the lesson has finished), then Ctrl+Q and
the exit screenshot as OUT/lessons-NAME.png, optimised with optipng when it is installed.
Needs Xvfb and xdotool (scripts/deps.sh).
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

# name, B's length in seconds (app/lab/lessons.cpp)
LESSONS = [("ndo", 8.0), ("networks", 8.0), ("chattering", 4.0), ("step", 4.0),
           ("paper_gains", 0.02), ("model_error", 8.0)]


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def wait_for(path, ok, timeout):
    t0 = time.time()
    m = None
    while time.time() - t0 < timeout:
        m = read_json(path)
        if isinstance(m, dict) and "display" in m and ok(m):
            return m
        time.sleep(0.1)
    return m


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--armlab", default=os.path.join(root, "build/release/app/armlab"))
    ap.add_argument("--out", default=os.path.join(root, "docs"))
    ap.add_argument("--only", nargs="*", default=None, help="lesson names")
    args = ap.parse_args()
    for tool in ("Xvfb", "xdotool"):
        if not shutil.which(tool):
            sys.exit(f"lesson_screenshots: needs {tool} (scripts/deps.sh)")
    if not os.access(args.armlab, os.X_OK):
        sys.exit(f"lesson_screenshots: no armlab binary at {args.armlab} (scripts/build.sh)")
    known = [n for n, _ in LESSONS]
    for n in args.only or []:
        if n not in known:
            sys.exit(f"lesson_screenshots: unknown lesson '{n}' (known: {', '.join(known)})")
    display = None
    for n in range(150, 250):
        if not os.path.exists(f"/tmp/.X11-unix/X{n}") and not os.path.exists(f"/tmp/.X{n}-lock"):
            display = f":{n}"
            break
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    env = dict(os.environ, DISPLAY=display, LIBGL_ALWAYS_SOFTWARE="1")
    failed = []
    try:
        for _ in range(200):
            if os.path.exists(f"/tmp/.X11-unix/X{display[1:]}"):
                break
            time.sleep(0.025)

        def sh(*cmd):
            subprocess.run(["xdotool", *cmd], env=env, check=False)

        def click(rect):
            sh("mousemove", str(int((rect[0] + rect[2]) / 2)), str(int((rect[1] + rect[3]) / 2)))
            time.sleep(0.15)
            sh("click", "1")
            time.sleep(0.2)

        for name, b_len in LESSONS:
            if args.only and name not in args.only:
                continue
            with tempfile.TemporaryDirectory(prefix="armlab_lesson_") as tmp:
                umap = os.path.join(tmp, "map.json")
                png = os.path.join(args.out, f"lessons-{name}.png")
                app = subprocess.Popen(
                    [args.armlab, "gui", "--config-dir", os.path.join(tmp, "config"),
                     "--scenario", os.path.join(root, "assets/scenarios/paper_spiral.json"),
                     "--size", "1280x800", "--quit-after", "180", "--ui-map", umap,
                     "--screenshot", png],
                    env=env, cwd=tmp, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
                m = wait_for(umap, lambda j: j["t"] > 0.05 and "menu:lessons" in j["widgets"], 60)
                ok = False
                if m:
                    click(m["widgets"]["menu:lessons"])
                    m = wait_for(umap, lambda j: f"lesson:{name}" in j["widgets"], 5)
                    click(m["widgets"][f"lesson:{name}"])
                    m = wait_for(umap, lambda j: j["display"]["lesson_running"] >= 0 or
                                 j["display"]["caption"] != "", 10)
                    m = wait_for(umap, lambda j: (j["display"]["lesson_arm"] == 1 and
                                                  j["display"]["t"] >= 0.9 * b_len) or
                                 "lesson finished" in j["status"], 120)
                    ok = bool(m) and m["display"]["caption"] != ""
                    sh("mousemove", "800", "150")  # no hover read-out over the scopes
                    time.sleep(0.3)
                sh("key", "ctrl+q")
                try:
                    app.wait(60)
                except subprocess.TimeoutExpired:
                    app.kill()
                    ok = False
                if not ok or not os.path.exists(png):
                    failed.append(name)
                    continue
                if shutil.which("optipng"):
                    subprocess.run(["optipng", "-quiet", "-o2", png], check=False)
                d = m["display"]
                print(f"{png}: {d['caption']}, arm {'B' if d['lesson_arm'] else 'A'} "
                      f"t = {d['t']:.3f} s, status '{m['status']}', "
                      f"{os.path.getsize(png) // 1024} KiB")
    finally:
        xvfb.terminate()
        xvfb.wait()
    if failed:
        sys.exit(f"lesson_screenshots: no screenshot of {', '.join(failed)}")


if __name__ == "__main__":
    main()
