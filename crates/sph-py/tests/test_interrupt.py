"""Ctrl-C during a long `step` stops it between chunks of whole steps with KeyboardInterrupt,
and the simulation stays usable."""

import signal
import subprocess
import sys
import textwrap
import time

PROGRAM = textwrap.dedent(
    """
    import sys, sph
    sim = sph.Simulation(sph.Scene.builtin("dam_break", particles=1500), backend="cpu")
    print("ready", flush=True)
    try:
        sim.step(10_000_000)
    except KeyboardInterrupt:
        steps = sim.steps
        sim.step(3)
        d = sim.diagnostics()
        print("interrupted", steps, sim.steps - steps, d["non_finite"], flush=True)
        sys.exit(0)
    print("not interrupted", flush=True)
    sys.exit(1)
    """
)


def test_ctrl_c_interrupts_a_long_step():
    proc = subprocess.Popen(
        [sys.executable, "-c", PROGRAM], stdout=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        sent = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
        waited = time.monotonic() - sent
    finally:
        proc.kill()
    assert proc.returncode == 0, out
    word, steps, more, non_finite = out.split()
    # It had run some steps, far fewer than asked, and goes on stepping afterwards.
    assert word == "interrupted" and 0 < int(steps) < 10_000_000
    assert int(more) == 3 and int(non_finite) == 0
    assert waited < 30, f"the interrupt took {waited:.1f} s"
