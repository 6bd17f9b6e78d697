"""The pinned numerical environment of the SOS search (:mod:`analysis.numerics.blas_env`)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from analysis.numerics import blas_env

PARENTS = {
    "default": {},
    "Prescott, one thread": {"OPENBLAS_CORETYPE": "Prescott", "OPENBLAS_NUM_THREADS": "1",
                             "OMP_NUM_THREADS": "1"},
}
"""The caller's environment: this machine's kernel, or the baseline one another CPU picks."""
_SCRIPT = ("import json; from analysis.numerics import blas_env; "
           "r, env = blas_env.call(blas_env.kernel_probe); "
           "print(json.dumps({'here': blas_env.kernel_probe(), 'pinned': r, 'env': env}))")


def _parent(extra: dict[str, str]) -> dict:
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("OPENBLAS_", "OMP_", "MKL_", blas_env.MARKER))} | extra
    out = subprocess.run([sys.executable, "-c", _SCRIPT], env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


@pytest.mark.skipif(not blas_env.can_pin()[0], reason="this CPU cannot run the pinned kernel")
def test_the_pinned_call_computes_the_same_bits_whatever_kernel_the_caller_runs():
    res = {name: _parent(env) for name, env in PARENTS.items()}
    a, b = res.values()
    # the callers themselves run different kernels (the probe tells them apart) ...
    if a["here"] == b["here"]:
        pytest.skip("the Prescott kernel rounds like this machine's default here")
    # ... and the pinned subprocess computes the same bits for both, and says so
    assert a["pinned"] == b["pinned"]
    for r in res.values():
        env = r["env"]
        assert env["pinned"] and env["why_not"] == "" and env["kernel_probe"] == r["pinned"]
        assert env["blas"] and all(x["kernel"] == blas_env.PIN["OPENBLAS_CORETYPE"]
                                   and x["threads"] == 1 for x in env["blas"])
        assert set(env["versions"]) == set(blas_env.LIBRARIES)


def test_the_pinned_environment_replaces_every_thread_and_kernel_variable(monkeypatch):
    base = {"PATH": "/bin", "OPENBLAS_CORETYPE": "Prescott", "OMP_NUM_THREADS": "8",
            "MKL_NUM_THREADS": "8", "OPENBLAS_VERBOSE": "2"}
    env = blas_env.pinned_environment(base)
    assert env["PATH"] == "/bin" and env[blas_env.MARKER] == "1"
    assert "OPENBLAS_VERBOSE" not in env
    assert all(env[k] == "1" for k in blas_env.THREAD_VARIABLES)
    assert env.get("OPENBLAS_CORETYPE") == (blas_env.PIN["OPENBLAS_CORETYPE"]
                                            if blas_env.can_pin()[0] else None)
    # a CPU that cannot run the kernel: no kernel variable, and the record says why
    monkeypatch.setattr(blas_env, "can_pin", lambda: (False, "the CPU lacks AVX2"))
    assert "OPENBLAS_CORETYPE" not in blas_env.pinned_environment(base)
    d = blas_env.describe()
    assert d["pinned"] is False and d["why_not"] == "the CPU lacks AVX2"


def test_the_pinned_call_hands_back_results_and_errors():
    assert blas_env.call(divmod, 17, 5)[0] == (3, 2)
    with pytest.raises(ValueError, match="invalid literal"):
        blas_env.call(int, "not a number")


def test_a_function_the_subprocess_cannot_import_runs_here_and_says_so():
    def local(x):
        return x + 1
    res, env = blas_env.call(local, 1)
    assert res == 2 and env["pinned"] is False and "not importable" in env["why_not"]
    assert blas_env._importable(blas_env.kernel_probe) and not blas_env._importable(local)
