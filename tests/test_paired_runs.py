"""``experiments.paired_runs``: two runs of compare paired episode by episode."""

from __future__ import annotations

import pytest

from experiments.paired_runs import main, paired_rows, read_table


def test_a_hand_case_and_the_refusals():
    before = read_table("episode,seed,object,family,a,b\n0,1,x,f,1,0\n1,2,y,f,0,0\n2,3,z,f,1,1\n")
    now = read_table("episode,seed,object,family,a,c\n0,1,x,f,0,1\n1,2,y,f,1,1\n2,3,z,f,1,1\n")
    ((name, then, later, d),) = paired_rows(before, now)  # b and c are in one table only
    assert name == "a" and then == later == 2 / 3
    assert (d.only_first, d.only_second, d.difference, d.p_value) == (1, 1, 0.0, 1.0)
    other = dict(now, object=["x", "y", "w"])
    with pytest.raises(ValueError, match="episodes differ"):
        paired_rows(before, other)
    with pytest.raises(ValueError, match="ragged"):
        read_table("seed,a\n1,1,1\n")
    with pytest.raises(ValueError, match="empty"):
        read_table("")


def test_a_table_against_itself_at_head_has_no_difference(tmp_path):
    """The committed table paired with the same table at HEAD: every difference 0, p 1."""
    import subprocess

    from experiments import ROOT

    head = subprocess.run(
        ["git", "show", "HEAD:results/compare_episodes.csv"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    (tmp_path / "now.csv").write_text(head)
    path = main(["--before", "HEAD", "--now", str(tmp_path / "now.csv"), "--out", str(tmp_path)])
    rows = [r for r in path.read_text().splitlines() if r.startswith("| ") and "%" in r][1:]
    assert len(rows) > 10
    assert all("+0.0 [" in r and r.rstrip().endswith("| 1 |") for r in rows), rows[:3]
