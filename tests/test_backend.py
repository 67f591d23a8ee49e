"""The compiled backend against CasADi's virtual machine; its cache, fallback and input handling.

The virtual machine evaluates the same generated expression graphs, so the two must agree to
rounding (1e-12 mm); the cache and fallback tests use a private cache folder each.
"""

from __future__ import annotations

import ctypes
import math
import warnings

import numpy as np
import pytest

from handsym import Hand, _functions, backend

NAMES = _functions.available()



def random_inputs(f, n, seed):
    """Angles in [-pi, pi] for the first input, mm-scale parameters for the others."""
    rng = np.random.default_rng(seed)
    sizes = f.input_sizes
    out = [rng.uniform(-math.pi, math.pi, (n, sizes[0]))]
    out += [rng.uniform(-120.0, 120.0, (n, s)) for s in sizes[1:]]
    return out


@pytest.mark.parametrize("name", NAMES)
def test_compiled_equals_vm_every_function(name):
    compiled = _functions.evaluator(name, "compiled")
    vm = _functions.evaluator(name, "vm")
    assert isinstance(compiled, backend.CompiledFunction)
    inputs = random_inputs(compiled, 64, seed=sum(map(ord, name)))
    got, want = compiled(*inputs), vm(*inputs)
    assert len(got) == len(want) == len(compiled.output_shapes)
    for g, w, (r, c) in zip(got, want, compiled.output_shapes):
        assert g.shape == w.shape == (64, r, c)
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-12)  # NaN where the VM has NaN
        # not a vacuous comparison of zeros or NaNs (a workspace set's solved joint is NaN
        # where it has no real root, as for many of these random inputs)
        finite = np.isfinite(w)
        assert finite.mean() > 0.2 and np.abs(g[finite]).max() > 1.0
    # one point at a time (the fast single path) equals the batch row: bit for bit, except
    # where batches run the derivation's structure-of-arrays kernel (its own cos/sin)
    soa = name in backend.load(_functions._module_of(name)).soa_functions
    for k in (0, 17, 63):
        single = compiled(*(x[k] for x in inputs))
        vm_single = vm(*(x[k] for x in inputs))
        for s, v, g in zip(single, vm_single, got):
            assert s.shape == v.shape == g.shape[1:]
            np.testing.assert_allclose(s, v, rtol=0, atol=1e-12)
            if soa:
                np.testing.assert_allclose(s, g[k], rtol=0, atol=1e-12)
            else:
                np.testing.assert_array_equal(s, g[k])


def test_shared_inputs_broadcast_and_conversions():
    f = _functions.evaluator("index_jacobian", "compiled")
    q, p = random_inputs(f, 50, seed=3)
    p0 = p[0]
    tip, J = f(q, p0)  # p shared by every posture
    tip_r, J_r = f(q, np.repeat(p0[None], 50, axis=0))
    np.testing.assert_array_equal(tip, tip_r)
    np.testing.assert_array_equal(J, J_r)
    tip1, J1 = f(q, p0[None])  # a one-row input is shared too
    np.testing.assert_array_equal(J1, J)
    # lists, float32, non-contiguous and Fortran-ordered arrays are converted, same numbers
    wide = np.zeros((50, 8))
    wide[:, ::2] = q
    for qq in (q.tolist(), np.asfortranarray(q), wide[:, ::2]):
        np.testing.assert_array_equal(f(qq, p0)[1], J)
    np.testing.assert_array_equal(f(q[5].tolist(), p0.tolist())[1], J[5])
    np.testing.assert_allclose(f(q.astype(np.float32), p0)[1],
                               f(q.astype(np.float32).astype(float), p0)[1], rtol=0, atol=0)


def test_outputs_are_views_of_one_column_major_buffer():
    f = _functions.evaluator("hand_fingertips", "compiled")
    q, p = random_inputs(f, 10, seed=4)
    (tips,) = f(q, p[0])
    assert tips.shape == (10, 3, 5)
    buf = tips.transpose(0, 2, 1)  # (N, cols, rows): what the C code wrote, in place
    assert buf.flags.c_contiguous and buf.base is tips.base
    # the memory holds each point's 3x5 matrix column by column (CasADi's layout), as the
    # virtual machine computes it
    (want,) = _functions.evaluator("hand_fingertips", "vm")(q, p[0])
    memory = np.frombuffer(buf.tobytes(order="A"), dtype=np.float64).reshape(10, 15)
    np.testing.assert_allclose(memory, [w.ravel(order="F") for w in want], rtol=0, atol=1e-12)
    assert np.abs(memory).max() > 1.0


def test_multithreaded_batch_equals_single_threaded(monkeypatch):
    f = _functions.evaluator("ring_jacobian", "compiled")
    n = 3 * backend.PARALLEL_MIN + 7  # above the threshold, not a multiple of the threads
    q, p = random_inputs(f, n, seed=5)
    monkeypatch.setattr(f, "_nthreads", 2)
    tip2, J2 = f(q, p)
    monkeypatch.setattr(f, "_nthreads", 1)
    tip1, J1 = f(q, p)
    np.testing.assert_array_equal(tip1, tip2)
    np.testing.assert_array_equal(J1, J2)
    np.testing.assert_array_equal(J2[n - 1], f(q[n - 1], p[n - 1])[1])


def test_input_errors_name_the_input():
    f = _functions.evaluator("thumb_fingertip", "compiled")
    with pytest.raises(ValueError, match=r"input q must have shape \(5,\) or \(N, 5\)"):
        f(np.zeros(4), np.zeros(7))
    with pytest.raises(ValueError, match=r"input p .*has 3 rows, another input has 2"):
        f(np.zeros((2, 5)), np.zeros((3, 7)))
    with pytest.raises(TypeError, match="takes 2 inputs"):
        f(np.zeros(5))
    with pytest.raises(KeyError, match="no generated function 'nope'"):
        _functions.evaluate("nope", np.zeros(5))
    with pytest.raises(ValueError, match="unknown backend 'gpu'; valid: auto, compiled, vm"):
        Hand(backend="gpu")


def test_hand_compiled_equals_vm_in_every_method():
    rng = np.random.default_rng(6)
    pose = np.eye(4)
    c, s = math.cos(0.4), math.sin(0.4)
    pose[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    pose[:3, 3] = [10.0, -20.0, 5.0]
    for side in ("right", "left"):
        hc = Hand(200.0, 85.0, side=side, wrist_pose=pose, backend="compiled")
        hv = Hand(200.0, 85.0, side=side, wrist_pose=pose, backend="vm")
        Q = hc.random_postures(20, rng)
        for q in (Q, Q[3]):
            for frame in ("wrist", "world"):
                np.testing.assert_allclose(hc.fingertips(q, frame), hv.fingertips(q, frame),
                                           rtol=0, atol=1e-12)
                for finger in hc.fingers:
                    np.testing.assert_allclose(hc.fingertip(finger, q, frame),
                                               hv.fingertip(finger, q, frame), rtol=0, atol=1e-12)
                    np.testing.assert_allclose(hc.jacobian(finger, q, frame),
                                               hv.jacobian(finger, q, frame), rtol=0, atol=1e-12)
                fc, fv = hc.frames(q, frame), hv.frames(q, frame)
                for finger in hc.fingers:
                    np.testing.assert_allclose(fc[finger], fv[finger], rtol=0, atol=1e-12)
    assert hc.with_wrist_pose(np.eye(4)).backend == "compiled"


def test_casadi_external_loads_the_compiled_library():
    q, p = random_inputs(_functions.evaluator("small_frames", "vm"), 1, seed=7)
    ext = _functions.compiled_function("small_frames")
    np.testing.assert_allclose(np.asarray(ext(q[0], p[0])),
                               np.asarray(_functions.function("small_frames")(q[0], p[0])),
                               rtol=0, atol=1e-12)
    # an input left out means zeros to CasADi; the compiled code must get a buffer for it
    got = ext(q=q[0])["frames"]
    want = _functions.function("small_frames")(q=q[0])["frames"]
    np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=0, atol=1e-12)


@pytest.mark.slow
def test_first_use_compiles_once_then_the_cache_is_reused(fresh_cache, capfd, monkeypatch):
    hand = Hand(backend="compiled")
    tips = hand.fingertips(hand.neutral_posture)
    err = capfd.readouterr().err
    assert "handsym: compiled the generated 'fk' functions" in err
    assert " s (cached in " in err
    assert len(list(fresh_cache.glob("fk-*.so"))) == 1
    assert len(list(fresh_cache.glob("fk-*.json"))) == 1

    # a new process (simulated: nothing loaded) finds the library and does not compile
    _functions._reset_compiled()

    def no_compile(*args, **kwargs):
        raise AssertionError("compiled again although the cache was warm")

    monkeypatch.setattr(backend, "_compile", no_compile)
    again = Hand(backend="compiled")
    np.testing.assert_array_equal(again.fingertips(again.neutral_posture), tips)
    assert "compiled the generated" not in capfd.readouterr().err
    assert _functions.backend_name("hand_fingertips", "compiled") == "compiled"


def test_cache_key_changes_when_the_generated_code_changes(copy_compile, fresh_cache,
                                                            monkeypatch):
    hand = Hand(backend="compiled")
    tips = hand.fingertips(hand.neutral_posture)
    source = backend.module_source("fk")
    compiler = backend.find_compiler()
    key = backend.cache_key(source, compiler)
    assert copy_compile.calls == [key]
    assert (fresh_cache / f"fk-{key}.so").exists()
    assert backend.cache_key(source + b"\n# edited\n", compiler) != key
    other_flags = backend.Compiler(compiler.command, compiler.version, ("-O1",))
    assert backend.cache_key(source, other_flags) != key
    other_version = backend.Compiler(compiler.command, compiler.version + " (patched)",
                                     compiler.flags)
    assert backend.cache_key(source, other_version) != key

    # edited generated code: a second library is compiled beside the first
    _functions._reset_compiled()
    monkeypatch.setattr(backend, "module_source", lambda module: source + b"\n# edited\n")
    again = Hand(backend="compiled").fingertips(hand.neutral_posture)
    edited = backend.cache_key(source + b"\n# edited\n", compiler)
    assert copy_compile.calls == [key, edited]
    assert sorted(p.name for p in fresh_cache.glob("fk-*.so")) == sorted(
        [f"fk-{key}.so", f"fk-{edited}.so"])
    np.testing.assert_array_equal(again, tips)


@pytest.mark.parametrize("cc", ["/nonexistent/cc", "false"])
def test_no_compiler_falls_back_to_the_vm_with_one_warning(fresh_cache, monkeypatch, cc):
    monkeypatch.setenv("CC", cc)
    hand = Hand(backend="auto")
    q = hand.random_postures(5, 8)
    with pytest.warns(RuntimeWarning, match="compiled backend unavailable.*virtual machine"):
        tips = hand.fingertips(q)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # one warning, not one per call
        hand.jacobian("index", q)
        hand.fingertips(q)
    assert _functions.backend_name("hand_fingertips", "auto") == "vm"
    np.testing.assert_allclose(tips, Hand(backend="vm").fingertips(q), rtol=0, atol=0)
    with pytest.raises(backend.CompileError, match="C compiler"):
        Hand(backend="compiled").fingertips(q)
    assert not list(fresh_cache.glob("*.so"))


def test_a_failing_compile_reports_the_compiler_output(fresh_cache, monkeypatch):
    monkeypatch.setenv("HANDSYM_CFLAGS", "-O2 -no-such-flag-xyz")
    with pytest.raises(backend.CompileError, match="no-such-flag-xyz"):
        _functions.evaluator("index_fingertip", "compiled")


@pytest.mark.parametrize("value", ["abc", "0", "-1"])
def test_a_bad_thread_count_is_its_error_before_any_compile(value, fresh_cache, monkeypatch):
    """A bad ``$HANDSYM_NUM_THREADS`` is a ValueError naming it before the cache is read: it
    was taken for a library that does not load (compiled again, then the VM with a warning)."""
    from handsym.ik import compiled

    def no_compile(*args, **kwargs):
        raise AssertionError("compiled although the thread count is bad")

    monkeypatch.setattr(backend, "_compile", no_compile)
    monkeypatch.setattr(compiled, "_compile", no_compile)
    monkeypatch.setenv("HANDSYM_NUM_THREADS", value)
    said = f"HANDSYM_NUM_THREADS must be a positive integer, got '{value}'"
    with pytest.raises(ValueError, match=said):
        backend.load("fk")
    with pytest.raises(ValueError, match=said):  # what Hand's calls take: no VM fallback
        _functions.evaluator("thumb_fingertip", "auto")
    with pytest.raises(ValueError, match=said):  # the compiled Newton loop of Hand.ik
        compiled.kernel("index", False)


def test_address_fallback_path_gives_the_same_numbers(monkeypatch):
    """Without the data-pointer shortcut (offset 0) arrays go through ``ctypes.data``."""
    lib = backend.load("fk")
    fast = lib.functions["middle_jacobian"]
    slow = backend.CompiledFunction("middle_jacobian", lib.meta["functions"]["middle_jacobian"],
                                    ctypes.CDLL(str(lib.path)), ctypes.PyDLL(str(lib.path)), 0)
    q, p = random_inputs(fast, 30, seed=9)
    for args in ((q, p), (q[4], p[4])):
        for a, b in zip(fast(*args), slow(*args)):
            np.testing.assert_array_equal(a, b)


def test_an_unusable_cache_folder_falls_back_too(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("HANDSYM_CACHE_DIR", str(blocker / "cache"))
    _functions._reset_compiled()
    try:
        with pytest.raises(backend.CompileError, match="cannot build or load"):
            _functions.evaluator("thumb_fingertip", "compiled")
        with pytest.warns(RuntimeWarning, match="compiled backend unavailable"):
            f = _functions.evaluator("thumb_fingertip", "auto")
        assert isinstance(f, _functions.VMFunction)
    finally:
        _functions._reset_compiled()


def test_concurrent_python_threads_get_their_own_results():
    """Single points keep the GIL in C, batches release it: neither shares buffers."""
    from concurrent.futures import ThreadPoolExecutor

    hand = Hand(backend="compiled")
    Qs = [hand.random_postures(n, seed) for seed, n in enumerate((1, 7, 5000, 1, 300, 6000))]
    want = [Hand(backend="vm").fingertips(Q) for Q in Qs]

    def work(k):
        out = []
        for _ in range(20):
            Q = Qs[k]
            out.append(hand.fingertips(Q[0]) if len(Q) == 1 else hand.fingertips(Q))
        return out

    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(work, range(len(Qs))))
    for k, outs in enumerate(results):
        for got in outs:
            np.testing.assert_allclose(got.reshape(want[k].shape), want[k], rtol=0, atol=1e-12)
