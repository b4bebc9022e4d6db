"""The keyed JSON-lines store mends a row in place and keeps every other."""

import json

from meanfuser_policy.eval.jsonl_rows import read_rows, write_rows


def test_rows_replace_an_earlier_row_of_the_same_checkpoint(tmp_path):
    out = tmp_path / "s.jsonl"
    write_rows([{"checkpoint": "a", "x": 1}, {"checkpoint": "b", "x": 1}], out)
    write_rows([{"checkpoint": "a", "x": 2}], out)
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert rows == [{"checkpoint": "a", "x": 2}, {"checkpoint": "b", "x": 1}]


def test_rows_keyed_by_several_fields_replace_only_the_row_with_all_of_them_equal(tmp_path):
    out, key = tmp_path / "p.jsonl", ("policy", "seed")
    write_rows([{"policy": "a", "seed": 1, "x": 1}, {"policy": "a", "seed": 2, "x": 1}], out, key=key)
    write_rows([{"policy": "a", "seed": 2, "x": 2}, {"policy": "b", "seed": 1, "x": 2}], out, key=key)
    assert read_rows(out, key) == {("a", 1): {"policy": "a", "seed": 1, "x": 1}, ("a", 2): {"policy": "a", "seed": 2, "x": 2},
                                   ("b", 1): {"policy": "b", "seed": 1, "x": 2}}


def test_a_missing_file_has_no_rows(tmp_path):
    assert read_rows(tmp_path / "none.jsonl") == {}
