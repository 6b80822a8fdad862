"""The ``flyby`` command line: help, version, the atmosphere calculator, error exits."""

import subprocess
import sys

import pytest

from flyby import __version__
from flyby.cli import main


def test_module_and_version():
    out = subprocess.run([sys.executable, "-m", "flyby", "--version"], capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == f"flyby {__version__}"


def test_help_lists_commands(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    assert "atmosphere" in capsys.readouterr().out


def test_no_command_prints_help(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_atmosphere_eq1(capsys):
    assert main(["atmosphere", "--height-m", "128", "--qnh-hpa", "1012", "--t0-degc", "18"]) == 0
    out = capsys.readouterr().out
    assert "2.23253e-05" in out and "5.25588" in out
    assert "996.893 hPa" in out


def test_atmosphere_inverse_and_speeds(capsys):
    assert main(["atmosphere", "--pressure-hpa", "1013.25", "--mach", "0.3"]) == 0
    out = capsys.readouterr().out
    assert "0.00 m" in out
    assert "Mach                   0.3000" in out


@pytest.mark.parametrize(("argv", "match"), [
    (["atmosphere", "--pressure-hpa", "-3"], "--pressure-hpa must be a positive"),
    (["atmosphere", "--height-m", "25000"], "h must be within"),
    (["atmosphere", "--height-m", "0", "--qnh-hpa", "0"], "--qnh-hpa must be a positive"),
])
def test_errors_exit_2_with_message(argv, match, capsys):
    assert main(argv) == 2
    assert match in capsys.readouterr().err
