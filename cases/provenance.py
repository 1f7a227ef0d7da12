"""Where a run or a record was computed: the commit of the checkout and the machine.

A breaking SPH flow amplifies a last-bit difference between two machines
(a processor's instruction sets, the numerical libraries' versions and
kernels, the number of threads) into a different runup, so every run's
summary and every validation record carries them.
"""
import os
import platform
import subprocess
from pathlib import Path


def machine():
    """The environment a record was computed in: processor, instruction sets, libraries, threads."""
    import numba
    import numpy as np
    import scipy
    cpu, flags = platform.processor() or "", set()
    try:
        info = Path("/proc/cpuinfo").read_text().splitlines()
        cpu = next((l.split(":", 1)[1].strip() for l in info if l.startswith("model name")), cpu)
        flags = next((set(l.split(":", 1)[1].split()) for l in info if l.startswith("flags")), flags)
    except OSError:
        pass
    blas = None
    try:
        cfg = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        blas = f"{cfg.get('name')} {cfg.get('version')}"
    except Exception:
        pass
    import llvmlite
    return {"processor": cpu, "machine": platform.machine(), "cores": os.cpu_count(),
            "isa": sorted(flags & {"sse4_2", "avx", "avx2", "fma", "avx512f", "avx512vl"}),
            "system": f"{platform.system()} {platform.release()}", "libc": "-".join(platform.libc_ver()),
            "python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "llvmlite": llvmlite.__version__, "blas": blas,
            "numba_threads": numba.config.NUMBA_NUM_THREADS}


def commit():
    """(commit, dirty) of the checkout the package runs from, or (None, None)."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10)
        if head.returncode != 0:
            return None, None
        # local changes to the code; not to the files the validations write (the records and
        # the docs' tables generated from them), which change while a tier is rewritten
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no",
                                "--", ".", ":!cases/records", ":!docs/validation.md", ":!README.md"],
                               capture_output=True, text=True, timeout=10)
        return head.stdout.strip(), bool(dirty.stdout.strip())
    except (OSError, subprocess.SubprocessError):
        return None, None
