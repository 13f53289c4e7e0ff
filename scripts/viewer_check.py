#!/usr/bin/env python3
"""Opens flexcut recordings in the real Rerun viewer and checks that their 3D views show the
machine, the way a person looking at the screen would.

The viewer is the one of the SDK's version (PyPI rerun-sdk==0.36.3), run under Xvfb with Mesa's
software Vulkan (Debian: xvfb, mesa-vulkan-drivers), taking its own screenshot with
`--screenshot-to`. For each screenshot the 3D view region is compared with the empty-grid
background by pixel statistics: the share of "machine pixels" (saturated colours of the
colour maps, or the light grey of visuals), which the dark green gradient and grid lines of an
empty view do not have.

A control recording with the bug this check was written for (a 3D view querying `modes/1/**`
while the data sits under the single escaped part `modes\\/1`) must come out empty, so the
statistic is shown to tell an empty view from a drawn one.

Usage: viewer_check.py FLEXCUT_BINARY WORKDIR [--docs DIR]
  --docs DIR  also copy the two screenshots of flexcut's recordings to DIR (for the README)
Prints one line per check and closes with "N passed, M failed"; exits 1 on any failure.
"""

import os
import subprocess
import sys
import time

from PIL import Image

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# logical window size; Xvfb's screen is made large enough for it
WINDOW = "1600x1000"
# the 3D view region of flexcut's default layout (left column, upper part) as shares of the
# screenshot's width and height: inside the machine view of a run and the mode view of a mode
# tab, clear of tab bars, labels and the time panel
REGION = (0.01, 0.08, 0.58, 0.58)
# a pixel is a machine pixel when its channels spread by more than this (colour-map colours;
# the background gradient spreads by about 40) or all exceed the second value (grey visuals;
# the background stays below about 100)
SATURATION, LIGHT = 80, 140
# at least this share of the region drawn for a view that shows the machine [-]; at most the
# second share for the empty control
DRAWN_MIN, EMPTY_MAX = 0.01, 0.002


def machine_share(png):
    im = Image.open(png).convert("RGB")
    w, h = im.size
    box = (int(REGION[0] * w), int(REGION[1] * h), int(REGION[2] * w), int(REGION[3] * h))
    reg = im.crop(box)
    data = reg.tobytes()
    n = len(data) // 3
    hits = 0
    for i in range(0, len(data), 3):
        r, g, b = data[i], data[i + 1], data[i + 2]
        if max(r, g, b) - min(r, g, b) > SATURATION or min(r, g, b) > LIGHT:
            hits += 1
    return hits / n


def screenshot(rrd, png, env):
    if os.path.exists(png):
        os.remove(png)
    t = time.time()
    p = subprocess.run(["rerun", rrd, "--window-size", WINDOW, "--screenshot-to", png], env=env, capture_output=True, text=True, timeout=300)
    # the viewer 0.36.3 exits with 102 after saving the screenshot (an upstream issue); the
    # file is what counts
    if not os.path.exists(png):
        raise RuntimeError(f"rerun {rrd}: no screenshot (exit {p.returncode}):\n{p.stderr[-3000:]}")
    return time.time() - t


def control_recording(path):
    import rerun as rr
    import rerun.blueprint as rrb

    rr.init("flexcut-viewer-check-control", recording_id="control")
    rr.save(path)
    rr.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    # the bug: one part "modes/1", escaped, under which a red box is drawn
    rr.log(["modes/1", "bodies", "box"], rr.Boxes3D(half_sizes=[[1.0, 0.5, 0.5]], colors=[[220, 30, 20]]), static=True)
    rr.send_blueprint(rrb.Blueprint(rrb.Spatial3DView(origin="/", contents=["+ modes/1/**"]), collapse_panels=True))
    rr.disconnect()


def main():
    args = sys.argv[1:]
    docs = None
    if "--docs" in args:
        i = args.index("--docs")
        docs = args[i + 1]
        del args[i : i + 2]
    flexcut, work = args
    os.makedirs(work, exist_ok=True)
    env = dict(os.environ)
    env.setdefault("XDG_RUNTIME_DIR", work)
    subprocess.run(["rerun", "analytics", "disable"], capture_output=True)
    display = ":%d" % (90 + os.getpid() % 9)
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "3400x2200x24", "-nolisten", "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    env["DISPLAY"] = display
    passed, failed = 0, 0
    try:
        time.sleep(1.5)
        if xvfb.poll() is not None:
            raise RuntimeError(f"Xvfb {display} did not start")
        arm = os.path.join(work, "arm.fxb")
        boom = os.path.join(work, "boom.urdf")
        subprocess.run([flexcut, "reduce", os.path.join(ROOT, "meshes/demo_arm/arm.msh"), "--material", "steel", "--interface", "pin_a:rbe2@0.075,0.15,0.125", "--interface", "pin_b:rbe2@1.525,0.15,0.125", "--modes", "20", "--orthonormalize", "-o", arm], check=True, capture_output=True)
        with open(os.path.join(ROOT, "models/demo_boom/boom.urdf")) as f:
            text = f.read()
        with open(boom, "w") as f:
            f.write(text.replace('file="arm.fxb"', f'file="{arm}"'))
        sim, modes, control = (os.path.join(work, n) for n in ("simulation.rrd", "system_modes.rrd", "control.rrd"))
        # 0.3 s of cutting: a small file the viewer has loaded when it takes the screenshot
        subprocess.run([flexcut, "simulate", boom, "--duration", "0.3", "--out", os.path.join(work, "sim"), "--rrd", sim], check=True, capture_output=True)
        subprocess.run([flexcut, "system-modes", boom, "--fmax", "200", "--rrd", modes], check=True, capture_output=True)
        # the EBZ75 of study 002: its platform reduced by `flexcut run` (cached by mesh hash),
        # then its first modes (the arm and head on the lifting cylinder, up to 160 Hz)
        ebz = os.path.join(work, "ebz75_system_modes.rrd")
        subprocess.run([flexcut, "run", os.path.join(ROOT, "models/ebz75"), "--out", os.path.join(work, "ebz75"), "--duration", "0.01"], check=True, capture_output=True)
        subprocess.run([flexcut, "system-modes", os.path.join(ROOT, "models/ebz75/ebz75.urdf"), "--fmax", "160", "--rrd", ebz], check=True, capture_output=True)
        control_recording(control)
        cases = [
            ("simulation recording: machine view drawn", sim, True),
            ("system-mode recording: mode 1 view drawn", modes, True),
            ("EBZ75 system-mode recording: mode 1 view drawn", ebz, True),
            ("control (query misses the escaped path): view empty", control, False),
        ]
        shots = {}
        for name, rrd, drawn in cases:
            png = rrd[:-4] + ".png"
            try:
                secs = screenshot(rrd, png, env)
                share = machine_share(png)
                ok = share >= DRAWN_MIN if drawn else share <= EMPTY_MAX
                bound = f">= {DRAWN_MIN}" if drawn else f"<= {EMPTY_MAX}"
                print(f"{'ok  ' if ok else 'FAIL'} {name}: machine pixels {share:.4f} of the 3D view region ({bound}); screenshot {png} in {secs:.1f} s")
                shots[rrd] = png
            except Exception as e:  # noqa: BLE001 (one case's failure is reported, the rest run)
                ok = False
                print(f"FAIL {name}: {e}")
            passed += ok
            failed += not ok
        if docs and failed == 0:
            os.makedirs(docs, exist_ok=True)
            # half size: the viewer renders at twice the logical window size
            for src, name in ((shots[sim], "viewer_simulation.png"), (shots[modes], "viewer_system_modes.png")):
                im = Image.open(src)
                im.resize((im.width // 2, im.height // 2), Image.LANCZOS).save(os.path.join(docs, name), optimize=True)
    except Exception as e:  # noqa: BLE001
        print(f"FAIL viewer check: {e}")
        failed += 1
    finally:
        xvfb.terminate()
    print(f"viewer: {passed} passed, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
