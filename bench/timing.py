"""Shared by the bench scripts: run a command as a timed child process."""
import os, shlex, subprocess, time


def timed(cmd, log):
    """Run cmd with its output appended to log (after a "$ cmd" line); return (exit code,
    wall s, CPU s of the child: user + sys, from os.wait4)."""
    t0 = time.monotonic()
    with open(log, "ab") as lf:
        lf.write(("$ " + " ".join(shlex.quote(c) for c in cmd) + "\n").encode())
        lf.flush()
        p = subprocess.Popen(cmd, stdout=lf, stderr=lf)
        _, status, ru = os.wait4(p.pid, 0)
    return os.waitstatus_to_exitcode(status), time.monotonic() - t0, ru.ru_utime + ru.ru_stime
