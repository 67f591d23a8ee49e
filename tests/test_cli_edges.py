"""The command line at its edges (issue 11): every bad path of every writing command, and the
other mistakes a user makes, give exit status 2 and exactly one line on stderr, no traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from handsym.cli import main
from handsym.errors import HandsymError, InputError, OutputPathError

#: Each writing command as argv with "{}" where the path goes.
FILE_COMMANDS = {
    "plot-posture": ["plot-posture", "{}"],
    # an object whose grasp passes the body checks
    "grasp --plot": ["grasp", "door_handle", "--task", "pull", "--plot", "{}"],
    "workspace --plot": ["workspace", "index", "--plot", "{}"],
    "export": ["export", "urdf", "-o", "{}"],
    "motion --plot": ["motion", "closing", "--plot", "{}"],
    "grasp --rollout": ["grasp", "mug", "--task", "move", "--simulate", "--rollout", "{}"],
    "population --out": ["population", "mug", "--task", "drink", "--n", "2", "--out", "{}"],
    "population --plot": ["population", "mug", "--task", "drink", "--n", "2", "--plot", "{}"],
    "view --export": ["view", "--export", "{}"],
}
#: The file extension each command writes (the others write images).
EXTENSION = {"export": "urdf", "population --out": "parquet", "view --export": "html"}


def _argv(template, path):
    return [str(path) if a == "{}" else a for a in template]


def _one_error_line(capsys, argv) -> str:
    assert main(argv) == 2
    cap = capsys.readouterr()
    lines = cap.err.splitlines()
    assert len(lines) == 1, cap.err
    assert lines[0].startswith(f"handsym {argv[0]}: error: ")
    assert "Traceback" not in cap.err
    return lines[0]


@pytest.fixture
def places(tmp_path, monkeypatch):
    """Bad places to write, relative to a fresh working folder: {case: (path, says)}."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a_file.png").write_bytes(b"not a folder")
    return tmp_path


def _file_cases(root: Path, ext: str) -> dict:
    return {
        "unwritable": (Path(f"/proc/handsym-test.{ext}"), "cannot write"),
        "a folder": (root, "is a folder"),
        "file as folder": (root / "a_file.png" / f"x.{ext}", "is a file, not a folder"),
        "missing folder": (root / "no_such_folder" / f"x.{ext}", "does not exist"),
        "no extension": (root / "out", "no extension"),
        "unknown extension": (root / "out.docx", "extension '.docx'"),
    }


CASES = ("unwritable", "a folder", "file as folder", "missing folder", "no extension",
         "unknown extension")


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("command", FILE_COMMANDS)
def test_bad_output_file(places, capsys, command, case):
    ext = EXTENSION.get(command, "png")
    path, says = _file_cases(places, ext)[case]
    line = _one_error_line(capsys, _argv(FILE_COMMANDS[command], path))
    assert says in line
    assert str(path) in line  # the exact file, not a renamed one
    assert sorted(p.name for p in places.iterdir()) == ["a_file.png"]  # nothing written


@pytest.mark.parametrize("case", ["unwritable", "file", "file as folder", "missing folder"])
def test_bad_demo_folder(places, capsys, case):
    path, says = {
        "unwritable": (Path("/proc/handsym-test"), "cannot create folder"),
        "file": (places / "a_file.png", "is a file, not a folder"),
        "file as folder": (places / "a_file.png" / "out", "is a file, not a folder"),
        "missing folder": (places / "no_such_folder" / "out", "does not exist"),
    }[case]
    line = _one_error_line(capsys, ["demo", "--out", str(path)])
    assert says in line and str(path) in line
    assert sorted(p.name for p in places.iterdir()) == ["a_file.png"]


def test_plot_posture_writes_the_named_file_and_warns_on_limits(places, capsys):
    assert main(["plot-posture", "hand.svg", "index_pip_flex=200"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0] == "wrote hand.svg"
    assert (places / "hand.svg").read_text().lstrip().startswith("<?xml")
    assert "index_pip_flex = 200.00 deg > upper limit" in out  # as `fk` says it


def test_joint_given_twice(capsys):
    line = _one_error_line(capsys, ["fk", "index_pip_flex=30", "q8=40"])
    assert "index_pip_flex (q8) given twice" in line


@pytest.mark.parametrize("argv, says", [
    (["workspace", "index", "--type", "1"], "--type has no effect without --list"),
    (["workspace", "index", "--which", "all"], "--which has no effect without --plot"),
    (["workspace", "index", "--n", "30"], "--n has no effect without --plot"),
    (["grasp", "mug", "--task", "move", "--rollout", "r.png"], "give --simulate too"),
])
def test_option_without_effect(capsys, argv, says):
    assert says in _one_error_line(capsys, argv)


@pytest.mark.parametrize("value", ["-inf", "-1e3", "-5"])
def test_negative_numbers_are_values(capsys, value):
    # `--hl -inf` must read as `--hl=-inf`: the model's own error, not argparse's usage text
    line = _one_error_line(capsys, ["fk", "--hl", value])
    assert "hl must be a positive, finite number of millimetres" in line


def test_negative_exponent_target_is_parsed(capsys):
    assert main(["ik", "--finger", "index", "--target", "-7.3", "59.9887", "-7.74e1",
                 "--frame", "local", "--hl", "200", "--json"]) == 0


def test_long_workspace_plot_shows_progress(places, capsys, monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(["workspace", "index", "--plot", "ws.png", "--n", "3"]) == 0
    cap = capsys.readouterr()
    assert "computing the envelope at n = 3" in cap.out
    total = cap.err.rsplit("set ", 1)[1].split()[2]
    assert f"set {total} of {total}" in cap.err  # every set reported, the last one too
    assert (places / "ws.png").stat().st_size > 0


def test_demo_help_says_what_it_does(capsys):
    with pytest.raises(SystemExit) as e:
        main(["demo", "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for words in ("forward kinematics", "inverse kinematics", "URDF", "mug", "workspace"):
        assert words in out


def test_unknown_object_fails_before_the_table(capsys):
    assert main(["objects", "mug", "teapot"]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""
    assert len(cap.err.splitlines()) == 1 and "unknown object 'teapot'" in cap.err


@pytest.mark.parametrize("command", [["objects"], ["grasp", "--task", "drink"],
                                     ["population", "--task", "drink", "--n", "2"]])
def test_folder_and_binary_object_files(tmp_path, capsys, command):
    folder = tmp_path / "objs"
    folder.mkdir()
    binary = tmp_path / "cup.toml"
    binary.write_bytes(bytes(range(128, 256)))
    head, rest = command[:1], command[1:]
    assert "is a folder" in _one_error_line(capsys, [*head, str(folder), *rest])
    line = _one_error_line(capsys, [*head, str(binary), *rest])
    assert str(binary) in line and "not a text" in line


def test_broken_pipe_is_quiet():
    # `handsym fk | head -1`: the reader leaves; no traceback
    cmd = [sys.executable, "-c", "import sys; from handsym.cli import main; sys.exit(main())",
           "fk"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         cwd=Path(__file__).parents[1])
    p.stdout.readline()
    p.stdout.close()
    err = p.stderr.read().decode()
    p.wait(timeout=60)
    p.stderr.close()
    assert err == ""


def test_errors_keep_their_builtin_types():
    from handsym.backend import CompileError
    from handsym.grasp import GraspError, ObjectFileError

    for cls, builtin in ((InputError, ValueError), (OutputPathError, ValueError),
                         (ObjectFileError, ValueError), (GraspError, ValueError),
                         (CompileError, RuntimeError)):
        assert issubclass(cls, HandsymError) and issubclass(cls, builtin)


@pytest.mark.slow
def test_two_hands_explanation_said_once(capsys):
    assert main(["grasp", "basketball", "--task", "hold"]) == 0
    out = capsys.readouterr().out
    explanation = out.split("\nright hand:")[0]
    assert "2 hands" in explanation
    for line in explanation.splitlines()[2:]:
        if line:
            assert explanation.count(line + "\n") == 1, line


@pytest.mark.parametrize("argv", [["fk", "--bogus"], ["workspace", "pinky"], [],
                                  ["ik", "--finger", "index"]])
def test_argparse_mistakes_are_one_line_too(capsys, argv):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and ": error: " in err and "--help" in err, err


def test_every_command_has_a_working_help(capsys):
    from handsym.cli import COMMANDS

    for name in COMMANDS:
        with pytest.raises(SystemExit) as e:
            main([name.replace("_", "-"), "--help"])
        assert e.value.code == 0, name
        assert capsys.readouterr().out.startswith("usage: handsym "), name


def test_grasp_headline_carries_the_mechanics_verdict(capsys, tmp_path):
    # the HL 165 hand's wrap of the bottle square to the palm (its file without oblique_deg:
    # the thumb beside the palm): every check passes, its statics cannot hold the bottle's
    # weight (too heavy: 114 N of the middle); the joystick's can
    from importlib.resources import files

    text = (files("handsym") / "data" / "objects" / "bottle.toml").read_text()
    square = tmp_path / "bottle.toml"
    square.write_text("\n".join(line for line in text.splitlines()
                                if not line.startswith("oblique_deg")))
    assert main(["grasp", str(square), "--task", "move", "--hl", "165", "--hb", "75"]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert head.startswith("bottle, task move: PG on the body") and \
        head.endswith("; the contacts cannot hold its load (statics, below)"), head
    # the shipped bottle's oblique wrap (the thumb round its far side) holds it
    assert main(["grasp", "bottle", "--task", "move", "--hl", "165", "--hb", "75"]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert head.startswith("bottle, task move: PG on the body") and ";" not in head, head
    assert main(["grasp", "joystick", "--task", "pull"]) == 0
    head = capsys.readouterr().out.splitlines()[0]
    assert head.startswith("joystick, task pull: PG on the stick") and ";" not in head, head


def test_grasp_simulate_makes_the_files_next_obliquity_when_the_first_drops(capsys,
                                                                           monkeypatch):
    """``--simulate`` on a grasp whose file lists several ways (the mug's oblique_deg = [30,
    20]): as plan() does, the next is made when the first drops the object (a stand-in physics
    check: the 30° wrap drops, the 20° one holds; the real one at HL 215:
    tests/test_grasp_holding.py, GATED)."""
    from types import SimpleNamespace

    from handsym.grasp import assess

    class Rollout(SimpleNamespace):  # what the command reads of a physics.Rollout
        def __str__(self):
            return f"physics: {'held' if self.held else 'dropped'} (a stand-in)"

        def to_dict(self):
            return {"held": self.held}

    def gate(p, **options):
        run = SimpleNamespace(held=p.variant != "oblique_deg = 30°", drift_mm=9.0,
                              drift_deg=1.0, name="-y")
        return Rollout(held=run.held, runs=(run,), worst=run), ""

    monkeypatch.setattr(assess, "gate", gate)
    assert main(["grasp", "mug", "--task", "move", "--simulate"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].endswith("; held in MuJoCo"), out
    assert "variant: the grasp 'side' made with oblique_deg = 30° drops the object in MuJoCo " \
           "(under '-y': 9.0 mm, 1.0°); made with oblique_deg = 20° it holds" in out


def test_grasp_says_which_figures_it_did_not_write(capsys, tmp_path, monkeypatch):
    """A figure asked for that cannot be drawn is named, never silently missing: the touch's
    physics check does not run (no rollout), a kept wrist out of reach (no plot, no physics),
    a refused grasp (no plot, no rollout)."""
    import handsym.grasp
    from handsym.grasp import GraspError

    roll, fig = tmp_path / "roll.png", tmp_path / "grasp.png"
    assert main(["grasp", "ball", "--task", "touch", "--simulate", "--rollout", str(roll)]) == 0
    out, err = capsys.readouterr()
    assert "note:" not in err  # HL 190, HB 90: inside the planner's range
    assert "physics: not checked (a touch holds nothing" in out
    assert f"no figure written to {roll} (--rollout): the physics check did not run" in out
    assert not roll.exists()
    assert main(["grasp", "bottle", "--task", "move", "--keep-wrist", "--simulate",
                 "--plot", str(fig), "--rollout", str(roll)]) == 1
    out = capsys.readouterr().out
    assert "physics: not checked (the object is out of reach)" in out
    for opt, path in (("--plot", fig), ("--rollout", roll)):
        assert f"no figure written to {path} ({opt}): the object is out of reach" in out
    assert not fig.exists() and not roll.exists()

    def refuse(*args, **kwargs):
        raise GraspError("the index cannot reach its contact (3.4 mm away)", "reach")

    monkeypatch.setattr(handsym.grasp, "plan", refuse)
    assert main(["grasp", "ball", "--task", "hold", "--plot", str(fig)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out == ["handsym grasp: no grasp: the index cannot reach its contact (3.4 mm away)",
                   f"no figure written to {fig} (--plot): there is no grasp to draw"]


def _cup(tmp_path, more: str = ""):
    """A cup's object file of geometry and tasks only, and ``more`` after them."""
    cup = tmp_path / "cup.toml"
    cup.write_text('name = "cup"\ndensity = 1.0\ntasks = ["move"]\n[[part]]\nname = "cup"\n'
                   'shape = "cylinder"\nradius = 35.0\nheight = 100.0\n'
                   'center = [0.0, 0.0, 50.0]\n' + more)
    return cup


def test_objects_says_a_file_without_a_decision_has_no_inputs(capsys, tmp_path):
    cup = _cup(tmp_path)
    assert main(["objects", str(cup)]) == 0
    out = capsys.readouterr().out
    assert "grasp auto: PG on the cup (wrap)" in out
    assert "decision inputs: none (the file gives no [decision]" in out
    assert main(["objects", "mug"]) == 0
    assert "decision inputs: task, temperature, weight" in capsys.readouterr().out


def test_a_decision_of_one_default_grasp_needs_no_encoding(capsys, tmp_path):
    """A [decision] with only its default grasp (no attribute to encode) loads and plans."""
    cup = _cup(tmp_path, '[decision]\ndefault = "body"\n'
               '[grasp.body]\npart = "cup"\naction = "PG"\nmethod = "wrap"\n')
    assert main(["objects", str(cup)]) == 0
    out = capsys.readouterr().out
    assert "grasp body: PG on the cup (wrap)" in out
    assert "decision inputs: none (the [decision] encodes no attribute" in out
    from handsym.grasp import load_object

    obj = load_object(cup)
    assert obj.decision.decide(obj.decision.encode()).grasp == "body"


def test_grasp_notes_a_hand_outside_the_planners_range(capsys):
    # planned anyway (a population's tails are), with one line on stderr saying so
    assert main(["grasp", "ball", "--task", "touch", "--hl", "230", "--hb", "70"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("ball, task touch: TO on the ball")
    assert ("handsym grasp: note: HL 230 mm, HB 70 mm is outside the sizes the planner is "
            "built and tested for (HL 160-220 mm, HB 70-100 mm); planned anyway") in err
