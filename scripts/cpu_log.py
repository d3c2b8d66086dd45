#!/usr/bin/python3
"""Compiler and linker launcher that logs CPU time: runs its arguments as a command and appends
"user<TAB>sys<TAB>wall<TAB>max-RSS-MiB<TAB>output" (seconds; output: the -o argument) to the file
named by $CPULOG. CPU time does not depend on how loaded the machine is; wall time does.

    CPULOG=$PWD/cpu.tsv cmake -S . -B build-cpu -DCMAKE_CXX_COMPILER_LAUNCHER=$PWD/scripts/cpu_log.py \\
        -DCMAKE_CXX_LINKER_LAUNCHER=$PWD/scripts/cpu_log.py -DETSDRE_PCH=ON
    CPULOG=$PWD/cpu.tsv CCACHE_DISABLE=1 cmake --build build-cpu -j2
    scripts/cpu_log.py --sum cpu.tsv      # CPU seconds per kind (pch, object, link), heaviest files
"""
import os
import resource
import subprocess
import sys
import time


def summarize(path):
    rows = [line.rstrip("\n").split("\t") for line in open(path) if line.strip()]
    kinds = {}
    for user, sys_, _, _, out in rows:
        kind = "pch" if out.endswith(".gch") else "object" if out.endswith(".o") else "link"
        cpu, n = kinds.get(kind, (0.0, 0))
        kinds[kind] = (cpu + float(user) + float(sys_), n + 1)
    total = sum(cpu for cpu, _ in kinds.values())
    parts = ", ".join(f"{k} {cpu:.1f} s ({n})" for k, (cpu, n) in sorted(kinds.items()))
    print(f"{path}: {total:.1f} CPU-s; {parts}")
    for user, sys_, _, _, out in sorted(rows, key=lambda r: -(float(r[0]) + float(r[1])))[:10]:
        print(f"  {float(user) + float(sys_):7.1f}  {out}")


def main():
    if len(sys.argv) > 2 and sys.argv[1] == "--sum":
        for path in sys.argv[2:]:
            summarize(path)
        return 0
    cmd = sys.argv[1:]
    start = time.time()
    rc = subprocess.call(cmd)
    wall = time.time() - start
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = cmd[cmd.index("-o") + 1] if "-o" in cmd[:-1] else "?"
    log = os.environ.get("CPULOG")
    if log:
        with open(log, "a") as f:
            f.write(f"{ru.ru_utime:.3f}\t{ru.ru_stime:.3f}\t{wall:.3f}\t{ru.ru_maxrss // 1024}\t{out}\n")
    return rc


if __name__ == "__main__":
    sys.exit(main())
