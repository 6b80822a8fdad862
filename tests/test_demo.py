"""`flowangles demo` runs the chain of commands on a small synthetic campaign."""

from flowangles.cli import main
from flowangles.commands.demo import NEEDS, steps


def test_demo_small(tmp_path, capsys):
    assert main(["demo", "--small", "--out", str(tmp_path / "d")]) == 0
    out = capsys.readouterr().out
    assert "[1/" in out and "$ flowangles simulate" in out
    assert "demo finished" in out
    assert (tmp_path / "d" / "sim" / "campaign" / "campaign.toml").is_file()


def test_chain_order_respects_needs(tmp_path):
    names = [argv[0] for _, _, argv in steps(tmp_path, 1, True)]
    for step, needs in NEEDS.items():
        assert all(names.index(n) < names.index(step) for n in needs)
    assert names[0] == "simulate" and names[-1] == "report"
