"""Soak benchmark: `pbd-ctrl run` paced at 2 kHz on absolute deadlines with the MuJoCo plant for
minutes, the bi-manual Cartesian impedance law holding the tubes (eq. 28-32), the MCAP log on.

It samples the daemon's resident memory (``VmRSS`` of ``/proc/<pid>/status``) every few seconds
and reads the run summary. A robot interface such as Franka's stops after 20 consecutive lost
packets, so the figure that matters is the longest run of consecutive missed deadlines, not the
count. Ends with one line
``minutes=<> ticks=<> overruns=<> overrun_run_max=<> rss_growth_kib=<> log_dropped=<> faults=<>``
(growth = the last sample minus the one after the first 10 s, when the log's buffers are warm).

Usage: ``python bench/soak.py [--minutes N] [--binary target/release/pbd-ctrl]``
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
#: the loop thread runs alone on the last CPU, the plant on the others (-1: no pinning)
CPU = os.cpu_count() - 1 if (os.cpu_count() or 1) >= 2 else -1
#: seconds between memory samples
SAMPLE_S = 2.0
#: warm-up before the reference memory sample [s]
WARMUP_S = 10.0

SCENARIO = """mode = "cartesian"
[plant]
duration = {duration}
prefix = "pbd/soak-{pid}"
[loop]
paced = true
cpu = {cpu}
[log]
path = "{log}"
[payload]
left_mass = 0.15
left_com = [0.04, 0.0, 0.0]
right_mass = 0.12
right_com = [0.04, 0.0, 0.0]
"""


def rss_kib(pid: int) -> int | None:
    """Resident set size of a process [KiB], or None when it has gone."""
    try:
        for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except (FileNotFoundError, ProcessLookupError):
        return None
    return None


def soak(binary: str, minutes: float, tmp: pathlib.Path) -> tuple[dict, list[tuple[float, int]]]:
    cfg = tmp / "soak.toml"
    cfg.write_text(SCENARIO.format(duration=60.0 * minutes, pid=os.getpid(), log=tmp / "soak.mcap", cpu=CPU))
    proc = subprocess.Popen([binary, "run", "--config", str(cfg)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    samples: list[tuple[float, int]] = []
    t0 = time.monotonic()
    while proc.poll() is None:
        r = rss_kib(proc.pid)
        if r is not None:
            samples.append((time.monotonic() - t0, r))
        time.sleep(SAMPLE_S)
    out, err = proc.communicate()
    sys.stderr.write(err)
    summary = next((json.loads(line)["pbd_ctrl"] for line in out.splitlines() if line.startswith('{"pbd_ctrl"')), None)
    if summary is None:
        raise SystemExit(f"soak: pbd-ctrl run failed (exit {proc.returncode}):\n{out}")
    return summary, samples


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=2.0, help="wall-clock minutes of the paced loop (default 2)")
    ap.add_argument("--binary", default=str(ROOT / "target" / "release" / "pbd-ctrl"))
    a = ap.parse_args(argv)
    if not 0.25 <= a.minutes <= 24 * 60:
        raise SystemExit(f"soak: --minutes {a.minutes}: must be in [0.25, 1440]")
    if not os.path.exists(a.binary):
        subprocess.run(["cargo", "build", "--release", "-p", "pbd-rt-ctrl"], cwd=ROOT, check=True)
    with tempfile.TemporaryDirectory() as d:
        s, samples = soak(a.binary, a.minutes, pathlib.Path(d))
    warm = [r for t, r in samples if t >= WARMUP_S] or [r for _, r in samples]
    growth = warm[-1] - warm[0] if warm else 0
    print(f"soak: {s['ticks']} ticks in {s['wall_s']:.1f} s, ended by {s['ended_by']}; SCHED_FIFO {s['sched_fifo']}, "
          f"mlockall {s['mlockall']}; jitter p99/max {s['jitter']['p99_us']}/{s['jitter']['max_us']} us; "
          f"RSS {warm[0] if warm else 0} -> {warm[-1] if warm else 0} KiB over {len(samples)} samples; "
          f"log {s['log_messages']} records")
    print(f"minutes={a.minutes:g} ticks={s['ticks']} overruns={s['overruns']} overrun_run_max={s['overrun_run_max']} "
          f"rss_growth_kib={growth} log_dropped={s['log_dropped']} faults={s['faults']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
