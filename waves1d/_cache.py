"""Keep numba's on-disk cache consistent across modules.

numba's ``cache=True`` keys a compiled function on its own source file only: a
kernel in ``kernels.py`` that inlines a helper of ``riemann.py`` or calls one
of ``dispersion.py`` keeps running the old helper after that file changes.
At import we hash every kernel source file of the package and, when the hash
differs from the one recorded beside the cache, drop the package's cache
files so that everything recompiles together.
"""
import hashlib
import os
from pathlib import Path

KERNEL_FILES = ("layout.py", "riemann.py", "dispersion.py", "kernels.py")


def refresh_stale_cache(package_dir, files=KERNEL_FILES, also=()):
    """Drop ``package_dir``'s numba cache files when its kernel ``files`` (paths relative to it) or
    the files ``also`` (absolute: kernels of another package its kernels call) changed."""
    package_dir = Path(package_dir)
    digest = hashlib.sha256()
    for p in [package_dir / name for name in files] + [Path(p) for p in also]:
        if p.exists():
            digest.update(p.read_bytes())
    stamp = digest.hexdigest()
    env_dir = os.environ.get("NUMBA_CACHE_DIR")
    cache_dir = Path(env_dir) if env_dir else package_dir / "__pycache__"
    stamp_file = cache_dir / f"wavecouple_kernels_{package_dir.name}.stamp"
    try:
        if stamp_file.exists() and stamp_file.read_text() == stamp:
            return False
        stems = tuple(Path(n).stem for n in files)
        # the cache files of subpackages' modules lie in their own __pycache__
        roots = [cache_dir] if env_dir else list(package_dir.rglob("__pycache__"))
        for root in roots:
            for f in root.rglob("*"):
                if f.suffix in (".nbi", ".nbc") and f.name.split(".")[0] in stems:
                    f.unlink(missing_ok=True)
        cache_dir.mkdir(parents=True, exist_ok=True)
        stamp_file.write_text(stamp)
    except OSError:
        return False  # a read-only install: numba falls back to its own checks
    return True
