"""Long calls let go of the interpreter, and Ctrl-C stops them."""

import signal
import subprocess
import sys
import threading
import time

import pytest

import spcoslam


def test_other_python_threads_run_while_a_session_is_simulated(small_scenario):
    ticks = []
    worker = threading.Thread(target=spcoslam.simulate, args=(small_scenario,))
    started = time.perf_counter()
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    # Held for the whole simulation, the interpreter would tick once or twice.
    assert len(ticks) > 10, (len(ticks), time.perf_counter() - started)


@pytest.mark.parametrize("method", ["A", "D"])
def test_ctrl_c_stops_learning_with_keyboard_interrupt(small_scenario, method):
    script = (
        "import signal, spcoslam, sys\n"
        # Python's own Ctrl-C handler, which it does not install when the parent ignores
        # SIGINT (as a shell does for a job started in the background).
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        f"session = spcoslam.simulate({str(small_scenario)!r})\n"
        "print('learning', flush=True)\n"
        f"spcoslam.learn(session, {method!r}, particles=30)\n"
        "print('finished', flush=True)\n"
    )
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "learning"
    time.sleep(0.5)
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=120)
    assert "KeyboardInterrupt" in err, err
    assert "finished" not in out
    assert child.returncode != 0
