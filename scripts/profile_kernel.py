"""Where the batch kernel's time goes: a sampled profile of the compiled functions.

Runs the nickel batch (``run_batch``, as ``kernel_ab.py``) under ``perf record``
(software clock ``cpu-clock``, so it works in a VM without hardware counters) attached to
this process after compilation, and names the samples: numba's JIT code has no symbols
for perf, so the script writes perf's map file ``/tmp/perf-<pid>.map`` from the
addresses of every compiled function and copies the functions' machine code, which
``objdump`` disassembles to put the samples on instructions. Numba inlines most of the
kernel, so a "function" here is what is left as its own symbol: ``lanes._probe`` (the
vectorised probe), ``lanes._chunk`` (the lanes' scalar resolve, impacts and event
bookkeeping, with ``kernel.flight_resolve`` inlined), ``kernel._lift_steps``, ...

Needs ``perf`` and ``objdump`` (binutils) on the PATH and permission to profile this
process (``perf_event_paranoid`` <= 2 for one's own processes). Compiles into a fresh
temporary cache (code loaded from numba's cache carries no IR to find function names in),
so a run costs the kernel's full compilation (about 40 s) before the profile.

    NUMBA_NUM_THREADS=1 python scripts/profile_kernel.py --tosses 300000 --top 8

Prints per-function shares of the kernel's samples and each function's hottest
instructions (a sample lands on the instruction after a stall or a mispredicted branch);
``--json`` prints the same as one JSON object.
"""

import argparse
import collections
import ctypes
import gc
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time


def _demangle(name):
    """coin_env.physics.lanes._probe from numba's Itanium-style mangled name."""
    m = re.match(r"_ZN(.*)", name)
    if not m:
        return name
    rest, parts = m.group(1), []
    while rest and rest[0].isdigit():
        n = re.match(r"\d+", rest).group(0)
        rest = rest[len(n):]
        parts.append(rest[:int(n)])
        rest = rest[int(n):]
    return ".".join(parts) or name


def _jit_functions():
    """(address, size, mangled name) of every compiled function of every loaded dispatcher."""
    import numba
    found = set()
    for obj in gc.get_objects():
        if not isinstance(obj, numba.core.registry.CPUDispatcher):
            continue
        for cres in list(obj.overloads.values()):
            lib = cres.library
            try:
                ir = lib.get_llvm_str()
            except Exception:        # noqa: BLE001 (a library without IR: nothing to name)
                continue
            for name in re.findall(r'^define [^@]*@"?([^"(]+)"?\(', ir, re.M):
                try:
                    addr = lib.get_pointer_to_function(name)
                except Exception:    # noqa: BLE001
                    continue
                if addr:
                    found.add((addr, name))
    rows = sorted(found)
    ends = [a for a, _ in rows[1:]] + [rows[-1][0] + 4096] if rows else []
    return [(a, min(e - a, 1 << 20), n) for (a, n), e in zip(rows, ends)]


def _disassemble(addr, size):
    """[(address, text)] of the machine code at addr (objdump of a copy of the bytes)."""
    with tempfile.NamedTemporaryFile(suffix=".bin") as f:
        f.write(ctypes.string_at(addr, size))
        f.flush()
        out = subprocess.run(["objdump", "-D", "-b", "binary", "-m", "i386:x86-64",
                              "--adjust-vma", hex(addr), f.name],
                             capture_output=True, text=True, check=True).stdout
    rows = []
    for line in out.splitlines():
        m = re.match(r"\s*([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*(.*)", line)
        if m and m.group(2):
            rows.append((int(m.group(1), 16), m.group(2).strip()))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tosses", type=int, default=300_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--top", type=int, default=8, help="hottest instructions per function")
    ap.add_argument("--frequency", type=int, default=4000, help="samples per second")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    for tool in ("perf", "objdump"):
        if subprocess.run(["which", tool], capture_output=True).returncode != 0:
            sys.exit(f"profile_kernel: needs `{tool}` on the PATH")
    work = tempfile.mkdtemp(prefix="coin-profile-")
    os.environ["NUMBA_CACHE_DIR"] = os.path.join(work, "cache")   # compile: IR for the names
    import numpy as np
    from coin_env.physics import Coin, run_batch
    coin = Coin(0.04, 0.4)
    theta = np.random.default_rng(args.seed).uniform(0.0, 2.0 * np.pi, args.tosses)
    t0 = time.perf_counter()
    run_batch(coin, theta[:64], 1e4, check=False)
    compile_s = time.perf_counter() - t0
    funcs = _jit_functions()
    with open(f"/tmp/perf-{os.getpid()}.map", "w") as f:
        for addr, size, name in funcs:
            f.write(f"{addr:x} {size:x} {name}\n")
    data = os.path.join(work, "perf.data")
    rec = subprocess.Popen(["perf", "record", "-q", "-e", "cpu-clock", "-F", str(args.frequency),
                            "-p", str(os.getpid()), "-o", data], stderr=subprocess.DEVNULL)
    time.sleep(1.0)                                  # let perf attach
    t0 = time.perf_counter()
    for _ in range(args.repeats):
        run_batch(coin, theta, 1e4, check=False)
    rate = args.repeats * args.tosses / (time.perf_counter() - t0)
    rec.send_signal(signal.SIGINT)
    rec.wait()
    ips = collections.Counter(
        int(line.strip(), 16) for line in subprocess.run(
            ["perf", "script", "-i", data, "-F", "ip"], capture_output=True, text=True,
            check=True).stdout.split() if line.strip())
    # the kernel's own functions (not numba's Python wrappers around them)
    kernel = [(a, s, n) for a, s, n in funcs if n.startswith("_ZN8coin_env")]
    shares = []
    for addr, size, name in kernel:
        hits = {ip: c for ip, c in ips.items() if addr <= ip < addr + size}
        if hits:
            shares.append((sum(hits.values()), addr, size, name, hits))
    total = sum(s[0] for s in shares) or 1
    report = {"tosses": args.tosses, "repeats": args.repeats, "seed": args.seed,
              "tosses_per_second_under_perf": rate, "compile_seconds": compile_s,
              "kernel_samples": total, "all_samples": sum(ips.values()), "functions": []}
    for n, addr, size, name, hits in sorted(shares, reverse=True):
        code = dict(_disassemble(addr, size))
        hot = sorted(hits.items(), key=lambda kv: -kv[1])[:args.top]
        report["functions"].append({
            "function": _demangle(name), "share": n / total, "samples": n,
            "hot": [{"offset": ip - addr, "share": c / total, "instruction": code.get(ip, "?")}
                    for ip, c in hot]})
    os.remove(f"/tmp/perf-{os.getpid()}.map")
    if args.json:
        print(json.dumps(report))
        return
    print(f"{report['kernel_samples']} kernel samples of {report['all_samples']} "
          f"({rate:.3g} tosses/s under perf; compiled in {compile_s:.0f} s)")
    for fn in report["functions"]:
        print(f"{100 * fn['share']:5.1f} %  {fn['function']}")
        for h in fn["hot"]:
            print(f"          {100 * h['share']:4.1f} %  +{h['offset']:#06x}  {h['instruction']}")


if __name__ == "__main__":
    main()
