"""The shared result-file writer: atomic writes, and merges that do not lose each other's records."""

from __future__ import annotations

import json
import threading
import time

import pytest

from share_rl import results as _results


def test_concurrent_merges_keep_every_record(tmp_path, monkeypatch):
    read = _results.stored_records

    def slow_read(path):  # widen the read-modify-write window so that unlocked merges would interleave
        records = read(path)
        time.sleep(0.3)
        return records

    monkeypatch.setattr(_results, "stored_records", slow_read)
    monkeypatch.setattr(_results, "git_rev", lambda: "abc")
    threads = [threading.Thread(target=_results.merge_results, args=("demo", [{"id": i}], lambda r: False, tmp_path))
               for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    records = json.loads((tmp_path / "demo.json").read_text())["records"]
    assert sorted(r["id"] for r in records) == [0, 1, 2]


def test_merge_replaces_what_it_supersedes_and_a_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    monkeypatch.setattr(_results, "git_rev", lambda: "abc")
    _results.merge_results("demo", [{"id": 0, "v": 1}, {"id": 1, "v": 1}], lambda r: False, tmp_path)
    _results.merge_results("demo", [{"id": 0, "v": 2}], lambda r: r["id"] == 0, tmp_path)
    path = tmp_path / "demo.json"
    assert json.loads(path.read_text())["records"] == [{"id": 1, "v": 1}, {"id": 0, "v": 2}]
    before = path.read_text()

    def disk_full(self, text, *args, **kwargs):  # writes part of the file, then fails
        with open(self, "w") as f:
            f.write(text[:10])
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_results.Path, "write_text", disk_full)
    with pytest.raises(OSError):
        _results.write_results("demo", [{"id": 9}], tmp_path)
    assert path.read_text() == before
    assert not list(tmp_path.glob("*.tmp")), "the failed write's temporary file must not be left behind"


def test_git_rev_is_dirty_for_code_changes_but_not_for_rewritten_results(tmp_path, monkeypatch):
    import subprocess

    def git(*args):
        subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=tmp_path, check=True,
                       capture_output=True)

    results = tmp_path / _results.RESULTS_SUBDIR
    results.mkdir(parents=True)
    (results / "speed.json").write_text("{}")
    (tmp_path / "code.py").write_text("x = 1\n")
    git("init", "-q")
    git("add", ".")
    git("commit", "-q", "-m", "start")
    monkeypatch.setattr(_results, "_CHECKOUT", tmp_path)
    clean = _results.git_rev()
    assert len(clean) == 40 and not clean.endswith("+dirty")
    (results / "speed.json").write_text('{"records": []}')  # an earlier benchmark of this commit wrote its result
    assert _results.git_rev() == clean
    (tmp_path / "code.py").write_text("x = 2\n")
    assert _results.git_rev() == clean + "+dirty"


def test_merge_can_give_each_record_the_commit_that_measured_it(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(_results, "git_rev", lambda: "first")
    _results.merge_results("demo", [{"id": 0}, {"id": 1}], lambda r: False, tmp_path)  # no per-record revs yet
    monkeypatch.setattr(_results, "git_rev", lambda: "second")
    merged = _results.merge_results("demo", [{"id": 1}], lambda r: r["id"] == 1, tmp_path, record_git_rev=True)
    assert merged == [{"git_rev": "first", "id": 0}, {"git_rev": "second", "id": 1}]
    monkeypatch.setattr(_results, "git_rev", lambda: "third")
    merged = _results.merge_results("demo", [{"id": 2}], lambda r: False, tmp_path, record_git_rev=True)
    assert [r["git_rev"] for r in merged] == ["first", "second", "third"], "a kept record keeps its own commit"
