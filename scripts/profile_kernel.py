"""Where the batch kernel's time goes: a sampled profile of the compiled functions.

Runs the nickel batch (``run_batch``, as ``kernel_ab.py``) under ``perf record``
(software clock ``cpu-clock``, so it works in a VM without hardware counters) attached to
this process after compilation, and names the samples itself: numba's JIT code has no
symbols for perf, so the script takes the address of every compiled function from numba
(its extent clamped to the memory mapping it lies in), assigns the sampled instruction
addresses to those functions, and copies their machine code, which ``objdump``
disassembles to put the samples on instructions. Numba inlines most of the
kernel, so a "function" here is what is left as its own symbol: ``columns._pass`` (the
vectorised search pass: probe and flight), ``lanes._chunk`` (the lanes' scalar resolve,
impacts and event bookkeeping, with ``kernel.flight_resolve`` inlined),
``kernel.lift_steps``, ...

Needs ``perf`` and ``objdump`` (binutils) on the PATH and permission to profile this
process (``perf_event_paranoid`` <= 2 for one's own processes). Compiles into a fresh
temporary cache (code loaded from numba's cache carries no IR to find function names in),
so a run costs the kernel's full compilation (about 40 s) before the profile.

    NUMBA_NUM_THREADS=1 python scripts/profile_kernel.py --tosses 300000 --top 8

Prints per-function shares of the kernel's samples and each function's hottest
instructions (under clock sampling a sample tends to land on the instruction after a
long-latency one); ``--json`` prints the same as one JSON object. Specialisations of one
function (numba's literal flags) are told apart by a ``#k`` suffix.
"""

import argparse
import collections
import ctypes
import gc
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time


def _demangle(name):
    """coin_env.physics.columns._pass from numba's Itanium-style mangled name."""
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


def _mappings():
    """[(start, end)] of this process's memory mappings (/proc/self/maps)."""
    out = []
    with open("/proc/self/maps") as f:
        for line in f:
            lo, hi = line.split()[0].split("-")
            out.append((int(lo, 16), int(hi, 16)))
    return out


def _jit_functions():
    """(address, size, mangled name) of every compiled function of every loaded dispatcher;
    a function extends to the next one's start or to the end of its memory mapping."""
    import numba
    found = set()
    for obj in gc.get_objects():
        try:
            if not isinstance(obj, numba.core.registry.CPUDispatcher):
                continue
        except Exception:            # noqa: BLE001 (e.g. a dead weak proxy among them)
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
    maps = _mappings()
    out = []
    for i, (addr, name) in enumerate(rows):
        end = next((hi for lo, hi in maps if lo <= addr < hi), addr)
        if i + 1 < len(rows):
            end = min(end, rows[i + 1][0])
        if end > addr:
            out.append((addr, end - addr, name))
    return out


def _labels(names):
    """Readable names; specialisations sharing one get #1, #2, ... in address order."""
    base = [_demangle(n) for n in names]
    count = collections.Counter(base)
    seen = collections.Counter()
    out = []
    for b in base:
        seen[b] += 1
        out.append(f"{b}#{seen[b]}" if count[b] > 1 else b)
    return out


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
        if shutil.which(tool) is None:
            sys.exit(f"profile_kernel: needs `{tool}` on the PATH")
    work = tempfile.mkdtemp(prefix="coin-profile-")
    try:
        report = _profile(args, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    if args.json:
        print(json.dumps(report))
        return
    print(f"{report['kernel_samples']} kernel samples of {report['all_samples']} "
          f"({report['tosses_per_second_under_perf']:.3g} tosses/s under perf; compiled in "
          f"{report['compile_seconds']:.0f} s)")
    for fn in report["functions"]:
        print(f"{100 * fn['share']:5.1f} %  {fn['function']}")
        for h in fn["hot"]:
            print(f"          {100 * h['share']:4.1f} %  +{h['offset']:#06x}  {h['instruction']}")


def _profile(args, work):
    """Compile into ``work``, sample the timed batches, and return the report (a dict)."""
    os.environ["NUMBA_CACHE_DIR"] = os.path.join(work, "cache")   # compile: IR for the names
    import numpy as np
    from coin_env.physics import Coin, run_batch
    coin = Coin(0.04, 0.4)
    theta = np.random.default_rng(args.seed).uniform(0.0, 2.0 * np.pi, args.tosses)
    t0 = time.perf_counter()
    run_batch(coin, theta[:64], 1e4, check=False)
    compile_s = time.perf_counter() - t0
    funcs = _jit_functions()
    data = os.path.join(work, "perf.data")
    rec = subprocess.Popen(["perf", "record", "-q", "-e", "cpu-clock", "-F", str(args.frequency),
                            "-p", str(os.getpid()), "-o", data], stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)                                  # let perf attach
    if rec.poll() is not None:
        sys.exit(f"profile_kernel: perf record could not attach: {rec.stderr.read().strip()}")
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
    labels = dict(zip((n for _, _, n in kernel), _labels([n for _, _, n in kernel])))
    shares = []
    for addr, size, name in kernel:
        hits = {ip: c for ip, c in ips.items() if addr <= ip < addr + size}
        if hits:
            shares.append((sum(hits.values()), addr, size, name, hits))
    total = sum(sh[0] for sh in shares)
    report = {"tosses": args.tosses, "repeats": args.repeats, "seed": args.seed,
              "tosses_per_second_under_perf": rate, "compile_seconds": compile_s,
              "kernel_samples": total, "all_samples": sum(ips.values()), "functions": []}
    for n, addr, size, name, hits in sorted(shares, reverse=True):
        code = dict(_disassemble(addr, size))
        hot = sorted(hits.items(), key=lambda kv: -kv[1])[:args.top]
        report["functions"].append({
            "function": labels[name], "share": n / total, "samples": n,
            "hot": [{"offset": ip - addr, "share": c / total, "instruction": code.get(ip, "?")}
                    for ip, c in hot]})
    return report


if __name__ == "__main__":
    main()
