"""The command line itself: start-up imports no library, -q/-v/--debug after the
sub-command, and only project errors become one-line messages."""

from __future__ import annotations

import subprocess
import sys

import pytest

from flexgage.cli import main

LIBRARIES = ("numpy", "scipy", "control", "matplotlib", "gmsh", "meshio", "cvxpy", "jinja2",
             "fem", "meshes", "placement", "synthesis")


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["run", "--help"], ["synth", "--help"]])
def test_app_cli_start_up_imports_no_library(argv):
    """``--version``/``--help`` stay fast: no numerical library is imported (the import, not
    the wall time, is tested: the machine's load makes timings noisy)."""
    code = ("import sys\nfrom flexgage.cli import main\ntry:\n    main(%r)\nexcept SystemExit:\n"
            "    pass\nprint(sorted(m for m in %r if m in sys.modules))" % (argv, LIBRARIES))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    loaded = p.stdout.strip().splitlines()[-1]
    if argv[0] == "synth":  # its options are generated from the design schema
        assert "control" not in loaded and "matplotlib" not in loaded, loaded
    else:
        assert loaded == "[]", loaded


def test_app_cli_options_after_the_command(tmp_path, capsys):
    p = tmp_path / "design.toml"
    assert main(["init", str(p), "-q"]) == 0 and capsys.readouterr().out == ""
    assert main(["init", str(p), "--force"]) == 0 and "wrote" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["-q", "init", str(p), "--force", "-v"])
    assert "exclude each other" in capsys.readouterr().err
    bad = tmp_path / "bad.toml"
    bad.write_text("[modes]\ncount = -1\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "r")]) == 2
    from flexgage.errors import DesignError

    with pytest.raises(DesignError):
        main(["run", str(bad), "--out", str(tmp_path / "r"), "--debug"])


def test_app_cli_bug_is_a_traceback(monkeypatch):
    """An exception that is not a project error (a bug) is not turned into exit status 2."""
    from flexgage.commands import init

    def broken(args):
        raise KeyError("bug")

    monkeypatch.setattr(init, "run", broken)
    with pytest.raises(KeyError):
        main(["init", "x.toml"])
