"""Long calls release the GIL, report progress, and stop on Ctrl-C (SIGINT to the process) within about a
second, as KeyboardInterrupt; an exception in the progress callback stops the call with that exception."""
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import hewmesh
from conftest import spheres

# A segmentation of many short iterations: EWCVT with a strong edge term on pure noise moves labels a
# little at each iteration for tens of iterations (each about 0.2 s on 2 cores).
LONG_SEGMENT = textwrap.dedent("""
    import sys, numpy as np, hewmesh
    img = np.random.default_rng(5).random((96, 96, 96), dtype=np.float32)
    seen = []
    def progress(stage, fraction, detail):
        if not seen:
            print("running", flush=True)
        seen.append(fraction)
    try:
        hewmesh.segment(img, classes=6, method="ewcvt", lambda_=0.5, bias=False, max_iter=1000, progress=progress,
                        device="cpu")
        print("finished", flush=True)
    except KeyboardInterrupt:
        print("interrupted after", len(seen), "iterations", flush=True)
        sys.exit(130)
""")


def test_sigint_interrupts_a_long_call_within_a_second(tmp_path):
    script = tmp_path / "long.py"
    script.write_text(LONG_SEGMENT)
    p = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=dict(os.environ))
    try:
        line = p.stdout.readline()
        assert line.strip() == "running", (line, p.stderr.read() if p.poll() is not None else "")
        time.sleep(0.5)
        assert p.poll() is None, "the call ended before the signal"
        sent = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=20)
        took = time.monotonic() - sent
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, (out, err)
    assert out.startswith("interrupted after"), out
    print(f"stopped {took:.2f} s after SIGINT")
    assert took < 1.5, f"took {took:.2f} s to stop"


def test_the_gil_is_released_during_a_long_call():
    img = spheres(40)
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.005)

    t = threading.Thread(target=tick)
    t.start()
    start = time.monotonic()
    try:
        hewmesh.mesh_tet(hewmesh.segment(img, spacing=(1, 1, 1))[0], flow="gho", steps=30)
    finally:
        done.set()
        t.join()
    elapsed = time.monotonic() - start
    # A thread holding the GIL for the whole call would leave the ticker one tick in ~elapsed seconds.
    gaps = np.diff(ticks)
    assert elapsed > 0.2 and len(ticks) > elapsed / 0.05, (elapsed, len(ticks))
    assert gaps.max() < 0.5


def test_progress_reports_each_stage_and_a_raising_callback_stops_the_call(tmp_path):
    calls = []
    labels, _ = hewmesh.segment(spheres(24), spacing=(1, 1, 1), progress=lambda s, f, d: calls.append((s, f, d)))
    assert calls and all(s == "segment" and 0 <= f <= 1 and d.startswith("iteration") for s, f, d in calls)

    class Stop(Exception):
        pass

    def stop(stage, fraction, detail):
        raise Stop(stage)

    with pytest.raises(Stop):
        hewmesh.segment(spheres(24), spacing=(1, 1, 1), progress=stop)
    stages = []
    hewmesh.run(spheres(24), tmp_path / "r", affine=np.eye(4), mesh_step=2, steps=5,
                progress=lambda s, f, d: stages.append((s, f)))
    names = [s for s, f in stages if f == 0]
    assert names[:3] == ["load", "segment", "mesh_grid"] and "pictures" in names
    assert all(any(s == n and f == 1 for s, f in stages) for n in names)
    with pytest.raises(Stop):
        hewmesh.run(spheres(24), tmp_path / "s", spacing=(1, 1, 1), progress=stop)
