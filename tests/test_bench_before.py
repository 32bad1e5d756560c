"""``experiments.bench_before``: a benchmark at a revision and now, alternating."""

from __future__ import annotations

import pytest

from experiments.bench_before import main, summary_lines, tables

AGENTS = """# Decision latency

Command: `python -m experiments.bench_agents`; load average 0.8.

| agent | median ms | p95 ms |
|---|---|---|
| scorer + CEM | {cem} | 5.2 |
| refined | {ref} | 20.8 |
{extra}
"""


def test_summary_puts_the_runs_side_by_side_and_leaves_out_rows_one_run_lacks():
    """Every row that all runs have, in the first run's order, each run's median and p95 in
    the order before 1, before 2, now 1, now 2; a row that one run lacks is left out."""
    before = [
        AGENTS.format(cem=5.3, ref=24.2, extra=""),
        AGENTS.format(cem=5.3, ref=23.2, extra=""),
    ]
    now = [
        AGENTS.format(cem=5.0, ref=15.7, extra="| new row | 1.0 | 2.0 |"),
        AGENTS.format(cem=5.0, ref=14.2, extra=""),
    ]
    lines = summary_lines("bench_agents", "6a301e3", before, now)
    assert "| refined | 24.2 | 23.2 | 15.7 | 14.2 |" in lines
    assert "| scorer + CEM | 5.3 | 5.3 | 5.0 | 5.0 |" in lines
    assert not any(line.startswith("| new row") for line in lines)
    assert "Rows that not every run has, left out: new row." in lines
    p95 = lines[lines.index("### p95 ms") :]
    assert "| refined | 20.8 | 20.8 | 20.8 | 20.8 |" in p95
    assert "--before 6a301e3 --bench bench_agents`" in lines[2]  # two rounds: the default


def test_tables_split_at_text_and_skip_separators():
    text = "| a | b |\n|---|:-:|\n| 1 | 2 |\ntext\n| c |\n|---|\n| 3 |\n"
    assert tables(text) == [[["a", "b"], ["1", "2"]], [["c"], ["3"]]]


def test_a_run_without_the_table_is_a_clear_error():
    with pytest.raises(ValueError, match="no table 2"):
        summary_lines("bench_planner", "abc", ["| a |\n|---|\n| 1 |"], ["| a |\n|---|\n| 1 |"])


def test_bad_options_stop_before_any_run(tmp_path, capsys):
    with pytest.raises(SystemExit, match="is not a revision"):
        main(["--before", "no-such-revision-xyz", "--out", str(tmp_path)])
    with pytest.raises(SystemExit) as exit_:  # at the parse: argparse's exit
        main(["--before", "HEAD", "--rounds", "0", "--out", str(tmp_path)])
    assert exit_.value.code == 2 and "argument --rounds: must be a positive integer" in (
        capsys.readouterr().err
    )
