"""One line naming this machine's CPU closely enough to tell two cloud hosts apart.

``/proc/cpuinfo``'s model name alone ("AMD EPYC") does not: the shared
machine the results were measured on has been an EPYC without AVX-512
(family 25) and one with it (family 26), and NumPy's float64 ``tan``, ``sin``
and ``cos`` are a different speed on each.  The benchmark scripts under
benchmarks/ that write a results file put this line in its header.
"""

from __future__ import annotations

import os
import platform


def cpu_line(cpuinfo: str | None = None) -> str:
    """``"AMD EPYC (family 26, model 2, AVX-512), x86_64, 2 cores"``; the bare processor name elsewhere.

    ``cpuinfo`` is the text of ``/proc/cpuinfo`` (read when not given).
    """
    if cpuinfo is None:
        try:
            with open("/proc/cpuinfo", encoding="utf-8") as f:
                cpuinfo = f.read()
        except OSError:
            cpuinfo = ""
    fields = {}
    for line in cpuinfo.splitlines():
        if not line.strip():
            break  # the first processor's block is enough
        key, _, value = line.partition(":")
        fields[key.strip()] = value.strip()
    name = fields.get("model name") or platform.processor() or "unknown CPU"
    details = []
    if "cpu family" in fields:
        details += [f"family {fields['cpu family']}", f"model {fields.get('model', '?')}"]
    if "flags" in fields:
        details.append("AVX-512" if "avx512f" in fields["flags"].split() else "no AVX-512")
    described = f"{name} ({', '.join(details)})" if details else name
    return f"{described}, {platform.machine()}, {os.cpu_count()} cores"


if __name__ == "__main__":
    print(cpu_line())
