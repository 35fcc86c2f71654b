"""What the machine did while a benchmark ran: the CPU seconds every process on it used (from
/proc/stat), the benchmark's own share, the rest (other processes), and the time the hypervisor
took (steal). The 1-minute load average alone cannot tell an idle machine from one whose host
is busy: the same code has measured 1.6x apart on two "idle" runs of one day, and steal or other
processes are what a reader needs to see to judge a figure."""

from __future__ import annotations

import os
import resource
import time


def _proc_stat() -> dict | None:
    """Jiffies of the `cpu` line of /proc/stat (None off Linux)."""
    try:
        with open("/proc/stat", encoding="ascii") as f:
            fields = f.readline().split()
    except OSError:
        return None
    names = ("user", "nice", "system", "idle", "iowait", "irq", "softirq", "steal")
    return {n: int(v) for n, v in zip(names, fields[1:])}


def _own_cpu_s() -> float:
    """CPU seconds of this process and its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


class MachineUse:
    """`with MachineUse() as use: ...` (or `use = MachineUse().start()` ... `use.stop()`), then
    `use.record()`: cores busy on average over the
    run (all processes), of them this benchmark's and others', and steal as a share of the
    machine's time. Cores are CPU seconds per wall second, so 2.0 is a fully busy 2-core box."""

    def start(self) -> "MachineUse":
        self._stat, self._own, self._t = _proc_stat(), _own_cpu_s(), time.perf_counter()
        self._load = os.getloadavg()[0]
        return self

    def stop(self) -> None:
        self._stat_end, self._own_end, self._t_end = _proc_stat(), _own_cpu_s(), time.perf_counter()

    def __enter__(self) -> "MachineUse":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def record(self) -> dict:
        wall = self._t_end - self._t
        own = (self._own_end - self._own) / wall
        out = {"cpus": os.cpu_count(), "wall_s": round(wall, 2), "load_1min_start": round(self._load, 2),
               "load_1min_end": round(os.getloadavg()[0], 2), "own_cores": round(own, 2)}
        if self._stat is None or self._stat_end is None:
            return out
        delta = {k: self._stat_end[k] - self._stat[k] for k in self._stat}
        hz = os.sysconf("SC_CLK_TCK")
        busy = sum(v for k, v in delta.items() if k not in ("idle", "iowait", "steal")) / hz / wall
        total = sum(delta.values()) or 1
        out.update({"busy_cores": round(busy, 2), "other_cores": round(max(busy - own, 0.0), 2),
                    "steal_share": round(delta["steal"] / total, 4)})
        return out


def describe(use: dict | None) -> str:
    """One phrase for a page: 'others 0.1 cores, steal 0%'."""
    if not use or "other_cores" not in use:
        return ""
    return f"others {use['other_cores']:.1f} cores, steal {100 * use['steal_share']:.0f}%"
