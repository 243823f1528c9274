"""Drives the fake UR controller with the independent PyPI `ur-rtde` client.

Usage: ur_rtde_oracle.py HOST PROGRAM_FILE HOME_Q TCP_POSE
(HOME_Q and TCP_POSE are comma-separated, as printed by the fake_controller example.)
Checks: dashboard (greeting, version, modes, play refused before upload), the receive
interface with its default variable set at 500 Hz (actual_q, actual_TCP_pose, modes,
runtime state, output registers), the IO interface (input registers 18-22, a standard
digital output), the script client uploading Carina's control program, a joint move through
the program's register protocol, and the heartbeat watchdog. Prints `ORACLE OK` at the end.
"""
import sys
import time

import dashboard_client
import rtde_io
import rtde_receive
import script_client


def check(cond, what):
    if not cond:
        raise SystemExit(f"ORACLE FAIL: {what}")
    print(f"ok: {what}", flush=True)


def close(a, b, tol):
    return len(a) == len(b) and all(abs(x - y) <= tol for x, y in zip(a, b))


def main():
    host, program, home_s, tcp_s = sys.argv[1:5]
    home = [float(x) for x in home_s.split(",")]
    tcp = [float(x) for x in tcp_s.split(",")]

    db = dashboard_client.DashboardClient(host)
    db.connect()
    check(db.isConnected(), "dashboard connected (greeting accepted)")
    check("5.11" in db.polyscopeVersion(), "PolyscopeVersion parsed: " + db.polyscopeVersion())
    check(db.robotmode() == "Robotmode: RUNNING", "robotmode RUNNING")
    check(db.safetystatus() == "Safetystatus: NORMAL", "safetystatus NORMAL")
    check(not db.running(), "no program running before upload")
    try:
        db.play()
        check(False, "play refused without a program")
    except RuntimeError as e:
        check("Failed to execute: play" in str(e), "play refused without a program")

    rr = rtde_receive.RTDEReceiveInterface(host)  # default variables, 500 Hz on e-Series
    check(rr.isConnected(), "receive interface connected")
    q0 = rr.getActualQ()
    check(close(q0, home, 1e-9), f"actual_q == home {q0}")
    check(close(rr.getActualTCPPose(), tcp, 1e-9), "actual_TCP_pose == FK(home)")
    check(rr.getRobotMode() == 7 and rr.getSafetyMode() == 1, "robot_mode 7, safety_mode 1")
    check(rr.getRuntimeState() == 1, "runtime_state STOPPED")
    t0 = rr.getTimestamp()
    time.sleep(0.2)
    dt = rr.getTimestamp() - t0
    check(0.15 < dt < 0.3, f"controller timestamp advances ({dt:.3f} s in 0.2 s)")

    io = rtde_io.RTDEIOInterface(host)
    hb = [0]

    def beat():
        hb[0] += 1
        io.setInputIntRegister(20, hb[0])

    io.setInputIntRegister(18, 0)  # sequence
    io.setInputIntRegister(19, 0)  # idle
    beat()

    sc = script_client.ScriptClient(host, 5, 11, 30002)
    sc.connect()
    check(sc.sendScript(program), "control program sent over the script port")
    deadline = time.time() + 3
    while time.time() < deadline and not (rr.getRuntimeState() == 2 and rr.getOutputIntRegister(13) == 1):
        beat()
        time.sleep(0.01)
    check(rr.getRuntimeState() == 2, "program playing after upload")
    check(rr.getOutputIntRegister(14) == 1, "program protocol version 1 in output_int_register_14")
    check(db.running(), "dashboard reports the program running")

    # A joint move (movej over 1.5 s) through the program's registers. ur-rtde's IO
    # interface writes double registers 18-22 only: joints 0-4 move, joint 5 keeps its target
    # register's value 0.0, which is home's wrist 3 angle.
    target = [home[0] + 0.3, home[1] - 0.1, home[2] + 0.15, home[3], home[4] + 0.2, 0.0]
    for i in range(5):
        io.setInputDoubleRegister(18 + i, target[i])
    io.setInputIntRegister(21, 1_500_000)  # duration, microseconds
    io.setInputIntRegister(19, 2)  # movej
    io.setInputIntRegister(18, 1)  # sequence number last: the command takes effect now
    start = time.time()
    mid_checked = False
    while time.time() - start < 5 and rr.getOutputIntRegister(15) != 1:
        beat()
        if not mid_checked and time.time() - start > 0.75:
            q = rr.getActualQ()
            frac = (q[0] - home[0]) / 0.3
            check(0.3 < frac < 0.7, f"halfway through the movej ({frac:.2f} of the way)")
            check(rr.getOutputIntRegister(13) == 2, "program status MOVING")
            mid_checked = True
        time.sleep(0.01)
    took = time.time() - start
    check(rr.getOutputIntRegister(12) == 1, "command acknowledged in output_int_register_12")
    check(rr.getOutputIntRegister(15) == 1, f"movej done in output_int_register_15 after {took:.2f} s")
    check(1.3 < took < 2.2, "movej took its duration")
    time.sleep(0.05)
    beat()
    q = rr.getActualQ()
    check(close(q, target, 1e-6), f"actual_q at the target {q}")

    io.setStandardDigitalOut(0, True)
    time.sleep(0.05)
    beat()
    check(rr.getDigitalOutState(0), "standard digital output 0 on (cautery)")

    # Host goes quiet: no heartbeat. The program must stop and switch output 0 off.
    quiet = time.time()
    while time.time() - quiet < 1 and rr.getRuntimeState() == 2:
        time.sleep(0.005)
    gone = time.time() - quiet
    check(rr.getRuntimeState() != 2, f"watchdog ended the program after {gone * 1000:.0f} ms")
    check(rr.getOutputIntRegister(13) == 3, "program status WATCHDOG_STOPPED")
    time.sleep(0.05)
    check(not rr.getDigitalOutState(0), "cautery output off after the watchdog")
    check(not db.running(), "dashboard: program no longer running")

    rr.disconnect()
    io.disconnect()
    db.disconnect()
    print("ORACLE OK", flush=True)


if __name__ == "__main__":
    main()
