"""The CUDA backend of the near field (``sph.device``) against the CPU's step.

Where there is no GPU these run the backend under numba's CUDA simulator
(``NUMBA_ENABLE_CUDASIM=1``, read when numba starts: a subprocess), which executes
the same kernels, their per-particle code the CPU kernels' own (``device_twin``), as
Python. A simulated kernel's arithmetic is Python's (its ``**`` and ``exp`` may differ
from the compiled ones in the last bit), so the two backends agree to round-off, not
bitwise; the sorted order (and so every sum's order) must be the same exactly.
Where numba-cuda and the CUDA toolkit's NVVM are installed, every kernel is also
compiled to PTX: what the simulator cannot tell (a construct the device compiler
refuses).
"""
import importlib.util
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import sph

SCRIPT = textwrap.dedent("""
    import json, sys
    import numpy as np
    import sph
    from sph import kernels as K

    dam = lambda x: np.where(np.asarray(x) < 0.1, 0.12, 0.0)
    SCENES = {
        "still_tank": lambda b: sph.WCSPH2D(0, 0.2, 0.02, surface=0.1, viscosity=sph.ViscosityArtificial(0.02),
                                            density_diffusion=sph.DensityDiffusionFourtakas(0.1), backend=b),
        "dam_break": lambda b: sph.WCSPH2D(0, 0.3, 0.02, surface=dam, viscosity=sph.ViscosityBreaking(0.02, 0.1),
                                           density_diffusion=sph.DensityDiffusionAntuono(0.1),
                                           kernel_gradient_correction=sph.KernelGradientCorrection(),
                                           friction=sph.BedFrictionManning(0.02), backend=b),
        "no_slip_tank": lambda b: sph.WCSPH2D(0, 0.2, 0.02, surface=0.1, viscosity=sph.ViscosityLaminar(1e-3),
                                              density_diffusion=sph.DensityDiffusionMolteni(0.1),
                                              wall_viscosity=True, backend=b),
        "open_channel": lambda b: sph.WCSPH2D(0, 0.3, 0.02, surface=0.1, velocity=0.2,
                                              viscosity=sph.ViscosityMixingLength(0.004, alpha=0.02),
                                              density_diffusion=sph.DensityDiffusionFourtakas(0.1),
                                              left=sph.OpenBoundary("discharge", q=0.02),
                                              right=sph.OpenBoundary("level", level=0.1),
                                              friction=sph.BedFrictionManning(0.02), backend=b),
    }
    def settled(b):
        m = sph.WCSPH2D(0, 0.2, 0.02, surface=0.1, viscosity=sph.ViscosityArtificial(0.02), backend=b)
        m.settle(2.5 * m.max_dt())  # three damped steps, then the clock restarts
        return m
    SCENES["settled_tank"] = settled
    out = {}
    for name, make in SCENES.items():
        runs = {}
        for b in ("cpu", "cuda"):
            m = make(b)
            for _ in range(3):
                m.step(m.max_dt())
                m.check()  # as the run loop does, every step: on the device
            # the walls-only scenes never read the particles on the host between steps
            transfers = m._device.transfers if b == "cuda" else 0
            P = m.particles
            runs[b] = (P.S[:K.NV_WORK, :P.n_used].copy(), P.pid[:P.n_used].copy(), m.n_fluid, m.time, transfers)
            # a density out of range on the device: named as on the CPU
            P.S[K.RHO, P.kind[:P.n_used].tolist().index(K.FLUID)] = 2000.0
            if b == "cuda":
                m._device.to_device()
            try:
                m.check()
                runs[b] += ("no error",)
            except sph.BlowUp as e:
                runs[b] += (str(e),)
        (a, pa, na, ta, _, ea), (c, pc, nc, tc, tr, ec) = runs["cpu"], runs["cuda"]
        scale = np.maximum(np.max(np.abs(a), axis=1, keepdims=True), 1e-30)
        out[name] = {"n": [int(na), int(nc)], "same_order": bool(np.array_equal(pa, pc)),
                     "rel": float(np.max(np.abs(a - c) / scale)) if a.shape == c.shape else None,
                     "time": [ta, tc], "transfers": tr, "errors": [ea, ec]}
    print(json.dumps(out))
""")


@pytest.fixture(scope="module")
def simulated():
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1", NUMBA_NUM_THREADS="1")
    r = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("name", ["still_tank", "dam_break", "no_slip_tank", "open_channel", "settled_tank"])
def test_simulated_device_agrees_with_cpu(simulated, name):
    r = simulated[name]
    assert r["n"][0] == r["n"][1] > 0
    # the device's sort is stable as the CPU's: the same particles in the same slots
    assert r["same_order"]
    # round-off: each row relative to its largest value; three steps of a few hundred
    # operations per particle in double precision stay far below 1e-12
    assert r["rel"] is not None and r["rel"] <= 1e-12
    assert r["time"][0] == r["time"][1]
    # the state check runs on the device and names a failure as the CPU's does
    assert "density out of range" in r["errors"][0] and r["errors"][0] == r["errors"][1]


def test_walls_only_scene_stays_on_the_device(simulated):
    # three steps of a tank with walls only (and the dam break's bed friction) cross to the
    # host never; the open sides of the channel read the particles on the host every step
    assert simulated["still_tank"]["transfers"] == 0
    assert simulated["dam_break"]["transfers"] == 0
    assert simulated["open_channel"]["transfers"] >= 3


def test_no_device_is_a_clear_error():
    from sph.device import DeviceUnavailable, device_status
    ok, what = device_status()
    if ok:
        pytest.skip(f"a CUDA device is present here: {what}")
    with pytest.raises(DeviceUnavailable, match='backend = "cuda": no CUDA device'):
        sph.WCSPH2D(0, 0.2, 0.02, surface=0.1, backend="cuda")
    with pytest.raises(ValueError, match="backend = 'gpu'"):
        sph.WCSPH2D(0, 0.2, 0.02, surface=0.1, backend="gpu")


def test_scene_key_without_a_device_stops_the_run(tmp_path):
    from sph.device import device_status
    if device_status()[0]:
        pytest.skip("a CUDA device is present here")
    r = subprocess.run([sys.executable, "-m", "cases", "run", "sph_still_tank", "--set", 'nearfield.backend="cuda"',
                        "--out", str(tmp_path / "r"), "--no-progress"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and 'nearfield.backend = "cuda"' in err[0] and '"cpu"' in err[0]
    assert not (tmp_path / "r" / "nearfield.nc").exists()


def _nvvm():
    """The CUDA toolkit's NVVM library where numba-cuda can find it, else None."""
    if importlib.util.find_spec("numba_cuda") is None:
        return None
    if os.environ.get("NUMBA_CUDA_NVVM"):
        return os.environ["NUMBA_CUDA_NVVM"]
    spec = importlib.util.find_spec("nvidia")
    for base in (spec.submodule_search_locations if spec else []):
        for sub in ("cuda_nvcc/nvvm/lib64/libnvvm.so", "cu13/nvvm/lib64/libnvvm.so"):
            if os.path.exists(os.path.join(base, sub)):
                return os.path.join(base, sub)
    return None


@pytest.mark.skipif(_nvvm() is None, reason="numba-cuda and the CUDA toolkit's NVVM are not installed "
                                            "(pip install 'wavecouple[cuda]')")
def test_every_kernel_compiles_to_ptx():
    import types
    import numba.cuda.dispatcher as dispatcher
    from sph.device import CudaBackend
    # no GPU: the device functions' compute capability is the PTX's target, not a device's
    dispatcher.get_current_device = lambda: types.SimpleNamespace(compute_capability=(8, 0))
    dam = lambda x: np.where(np.asarray(x) < 0.1, 0.12, 0.0)  # noqa: E731
    patterns = [dict(viscosity=sph.ViscosityArtificial(0.02, beta=1.0),
                     density_diffusion=sph.DensityDiffusionFourtakas(0.1)),
                dict(viscosity=sph.ViscosityBreaking(0.02, 0.1), density_diffusion=sph.DensityDiffusionAntuono(0.1),
                     kernel_gradient_correction=sph.KernelGradientCorrection()),
                dict(viscosity=sph.ViscosityMixingLength(0.003), density_diffusion=sph.DensityDiffusionMolteni(0.1)),
                dict(viscosity=sph.ViscosityLaminar(1e-3), wall_viscosity=False,
                     friction=sph.BedFrictionManning(0.01)), {}]
    names = set()
    for kw in patterns:
        m = sph.WCSPH2D(0, 0.3, 0.02, surface=dam, **kw)
        m._device = CudaBackend(m, compile_only=True)
        m.step(m.max_dt())
        m.step(m.max_dt())
        m.check()
        ptx = m._device.ptx()
        assert all(".entry" in text for _, text in ptx)
        names |= {n for n, _ in ptx}
    assert {"pair_step", "walls", "count_cells", "scatter", "scan_chunks", "pressure", "friction",
            "first_bad"} <= names


def test_check_names_the_backend_and_the_device():
    from sph.device import device_status
    r = subprocess.run([sys.executable, "-m", "cases", "check", "sph_still_tank"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    line = [ln for ln in r.stdout.splitlines() if "backend:" in ln]
    assert len(line) == 1 and "backend: cpu" in line[0]
    assert ("no CUDA device here" in line[0]) != device_status()[0]
    # under the simulator a device is present, and a scene asking for it is checked on it
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1")
    r = subprocess.run([sys.executable, "-m", "cases", "check", "sph_still_tank", "--set",
                        'nearfield.backend="cuda"'], capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    assert "backend: cuda on numba's CUDA simulator" in r.stdout


def test_summary_names_the_backend():
    from cases.nearfield import build_nearfield, numerics_summary, settings
    from cases.scene import load_scene
    scene = load_scene("sph_still_tank", [("nearfield.dx", 0.05)])
    out = numerics_summary(settings(scene), build_nearfield(scene), scene)
    assert out["backend"]["value"] == "cpu" and "thread" in out["backend"]["source"]
