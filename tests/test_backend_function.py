"""Run-time CasADi functions compiled into the backend's cache (handsym.backend_function): the
same floats as the virtual machine, one compile per key, the VM without a compiler."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from handsym import Hand, backend, backend_function, lsq
from handsym.grasp import ik


def _small(name="hs_test_small", scale=2.0):
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    y = ca.vertcat(ca.sin(x[0]) * p[0], ca.sqrt(x[1] ** 2 + p[1]), scale * x[2] ** 3)
    return ca.Function(name, [x, p], [y, ca.jacobian(y, x)])


def test_a_small_function_compiles_once_and_is_reused(fresh_cache, capfd):
    F = _small()
    C = backend_function.compiled(F, "compiled")
    assert C.class_name() == "External" and C.name() == F.name()
    assert capfd.readouterr().err.count("handsym: compiled hs_test_small") == 1
    X, P = np.random.default_rng(1).uniform(-2, 2, (3, 50)), np.array([[1.5], [0.3]])
    for a, b in zip(F.map(50)(X, P), C.map(50)(X, P)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert len(list(fresh_cache.glob("fn_hs_test_small-*.so"))) == 1

    # a new process (nothing loaded): the cache is used; another function: another key
    from handsym import functions
    functions._reset_compiled()
    backend_function.compiled(F, "auto")
    assert "compiled" not in capfd.readouterr().err
    backend_function.compiled(_small(scale=3.0), "auto")
    assert capfd.readouterr().err.count("handsym: compiled hs_test_small") == 1
    assert len(list(fresh_cache.glob("fn_hs_test_small-*.so"))) == 2


def test_a_truncated_library_is_compiled_again(fresh_cache, damaged_cache, capfd):
    F = _small("hs_test_truncated")
    backend_function.compiled(F, "compiled")
    (so,) = fresh_cache.glob("fn_hs_test_truncated-*.so")
    other = damaged_cache(so, 500)
    capfd.readouterr()
    C = backend_function.compiled(F, "compiled")
    assert capfd.readouterr().err.count("compiled hs_test_truncated") == 1
    assert (other / so.name).stat().st_size == so.stat().st_size
    x, p = np.array([0.3, -1.0, 2.0]), np.array([1.0, 0.5])
    np.testing.assert_array_equal(np.asarray(C(x, p)[0]), np.asarray(F(x, p)[0]))


def test_without_a_compiler_the_vm_with_one_warning(fresh_cache, monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    F = _small("hs_test_nocc")
    with pytest.warns(RuntimeWarning, match="hs_test_nocc runs in CasADi's virtual machine"):
        assert backend_function.compiled(F, "auto") is F
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert backend_function.compiled(F, "auto") is F  # warned once
    assert backend_function.compiled(F, "vm") is F
    with pytest.raises(backend.CompileError):
        backend_function.compiled(F, "compiled")
    assert not list(fresh_cache.glob("*.so"))


def test_the_pad_iteration_compiled_gives_the_vms_floats():
    """The grasp IK's iteration (the index pad's point and facing): the compiled library and
    the VM agree bit for bit on a batch of real problems (what keeps plans unchanged)."""
    hand = Hand()
    vm, comp = ik._lsq("index", "pose", "vm"), ik._lsq("index", "pose", "auto")
    assert comp.class_name() == "External" and vm.class_name() == "SXFunction"
    idx = list(hand.finger_joints("index"))
    lo, hi = hand.joint_limits[idx].T
    Z0 = hand.random_postures(12, rng=3)[:, idx]
    T = np.c_[hand.fingertip("index", hand.random_postures(12, rng=4)),
              np.tile([0.0, 0.0, 15.0], (12, 1))]
    p = np.r_[hand.parameters("index"), 0.6, 0.0, 15.0]
    a = lsq.solve(vm, T, Z0, lo, hi, p, stop=1e-3, far=40.0)
    b = lsq.solve(comp, T, Z0, lo, hi, p, stop=1e-3, far=40.0)
    np.testing.assert_array_equal(a.z, b.z)
    np.testing.assert_array_equal(a.iterations, b.iterations)
    assert (a.iterations > 0).all()
